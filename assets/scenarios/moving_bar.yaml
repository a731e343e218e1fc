# A moving obstacle: the ball of Fig. 2 falls while a kinematic bar (2 cm x 30 cm, upright) slides
# from left to right at 1.2 m/s between the limb and the ball, crossing x ≈ 0.5 m at t ≈ 0.25 s,
# when the hand would be reaching up for the ball. The planner sees the bar's image move through
# the handspace and must go around it or let it pass; touching it with any segment is `collided`.
# The base of suites/moving-obstacle.yaml, which varies the bar's height, start and speed.
# Units: m, s, kg, deg.
name: moving_bar
description: The Fig. 2 ball falls while an upright bar slides across the limb's way at 1.2 m/s.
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
  - name: bar
    role: obstacle
    shape: {type: box, size: [0.02, 0.30]}
    motion: {type: kinematic, position: [0.20, 0.25], velocity: [1.2, 0]}
planner:
  space: H3
