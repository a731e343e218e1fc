# The paper's Fig. 2A: a ball falls past the limb; no obstacles. Both the rigid wrist (H2) and the
# bending wrist (H3) can hit it: the earliest hand contact is at t ≈ 0.24 s, and the ball is in
# play until it falls below z = -0.05 m (t ≈ 0.36 s), so each has ~0.1 s of margin.
# Units: m, s, kg, deg.
name: fig2_falling_ball
description: A 3 cm ball dropped at rest from (0.58, 0.60) m falls past the limb.
limb:
  include: ../limbs/default.yaml
world:
  gravity: 9.81            # m/s², along -z
  ground_z: -1.0           # m, out of the limb's reach (0.72 m + radius)
  duration: 0.6            # s
  physics_rate: 1000       # Hz
  control_rate: 100        # Hz (must divide physics_rate)
objects:
  - name: ball
    role: target
    shape: {type: sphere, radius: 0.03}
    motion: {type: dynamic, position: [0.58, 0.60], velocity: [0, 0]}
    mass: 0.05
    restitution: 0.3
    lost_below: -0.05      # m: below this the ball is out of play (trial `missed`)
planner:
  space: H3
