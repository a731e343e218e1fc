# Dodge: a stone falls onto the resting forearm a little before the target ball comes within
# reach, and a dart (a small bar) flies leftwards across the workspace while the hand reaches up.
# Holding still is a collision (the stone lands on the forearm at t ≈ 0.2 s); going straight for
# the ball meets the dart. The limb has to step aside, let the dart pass and catch the ball after
# (caught at t ≈ 0.35 s). Touching the stone or the dart with any segment is `collided`.
# The base of suites/dodge.yaml, which varies when and where each of the three arrives.
# Units: m, s, kg, deg.
name: dodge
description: A stone falls onto the resting forearm and a dart flies across before the target ball comes within reach.
limb:
  include: ../limbs/default.yaml
world:
  gravity: 9.81
  ground_z: -1.0
  duration: 0.8
  physics_rate: 1000
  control_rate: 100
objects:
  - name: ball
    role: target
    shape: {type: sphere, radius: 0.03}
    motion: {type: dynamic, position: [0.50, 0.95], velocity: [0, 0]}
    mass: 0.05
    restitution: 0.3
    lost_below: -0.05
  - name: stone
    role: obstacle
    shape: {type: sphere, radius: 0.035}
    motion: {type: dynamic, position: [0.32, 0.03], velocity: [0, 0]}
    mass: 0.2
    restitution: 0.2
  - name: dart
    role: obstacle
    shape: {type: box, size: [0.12, 0.02]}
    motion: {type: kinematic, position: [1.10, 0.30], velocity: [-2.0, 0]}
planner:
  space: H3
