# Two balls: the 3 cm target of Fig. 2 and a 4 cm ball to avoid (role obstacle, dynamic), dropped
# together so that the obstacle falls 20 cm below and 8 cm inside the target, between it and the
# limb. Both fall alike, so the obstacle stays in the way of the early contact: the hand must
# reach round it (or wait until it has passed) and touch only the target; touching the obstacle
# ball with any segment is `collided`. The base of suites/two-balls.yaml.
# Units: m, s, kg, deg.
name: two_balls
description: A target ball falls with a second ball to avoid 20 cm below it, between it and the limb.
limb:
  include: ../limbs/default.yaml
world:
  gravity: 9.81
  ground_z: -1.0
  duration: 0.7
  physics_rate: 1000
  control_rate: 100
objects:
  - name: ball
    role: target
    shape: {type: sphere, radius: 0.03}
    motion: {type: dynamic, position: [0.58, 0.60], velocity: [0, 0]}
    mass: 0.05
    restitution: 0.3
    lost_below: -0.05
  - name: other
    role: obstacle
    shape: {type: sphere, radius: 0.04}
    motion: {type: dynamic, position: [0.50, 0.40], velocity: [0, 0]}
    mass: 0.05
    restitution: 0.3
planner:
  space: H3
