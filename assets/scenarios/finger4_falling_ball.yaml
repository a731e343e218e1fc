# A limb of 4 segments (assets/limbs/finger4.yaml: the hand split into a palm and a finger) holds
# its finger level, and a 3 cm ball falls onto the finger: a catch by the finger, the fourth
# segment. The scene for limbs beyond the paper's 2 and 3 DoF in the Bullet world and the
# controller ABI. gcm-h4 plans it in H4; the H2/H3 planners (gcm-h2, gcm-h3, oracle) refuse this limb
# with the reason.
# Units: m, s, kg, deg.
name: finger4_falling_ball
description: A 3 cm ball dropped at rest onto the level finger of a 4-segment limb.
limb:
  include: ../limbs/finger4.yaml
  initial: {shoulder: -60, elbow: 100, wrist: 0, fingers: [-20]}   # the finger level, from (0.498, -0.133) to (0.548, -0.133)
world:
  gravity: 9.81
  ground_z: -1.0
  duration: 0.5
  physics_rate: 1000
  control_rate: 100
objects:
  - name: ball
    role: target
    shape: {type: sphere, radius: 0.015}
    motion: {type: dynamic, position: [0.523, 0.05], velocity: [0, 0]}   # above the finger's middle
    mass: 0.05
    restitution: 0.3
    lost_below: -0.4
