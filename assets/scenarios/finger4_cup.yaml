# A ball held in a V between two posts at the edge of the limb's reach (0.60 m from the shoulder,
# 0.72 m the limb's full length): only a hand that bends twice gets in. The 4-segment limb
# (assets/limbs/finger4.yaml: palm 7 cm + finger 5 cm) reaches over the left post, turns its palm
# down and curls the finger into the V; the 3-segment limb of the same lengths (a rigid 12 cm hand)
# cannot touch the ball anywhere without touching a post: no configuration of its handspace H3
# (r = 64 × 32 levels, the hand inflated 5 mm towards the ball, no margin at the posts) does,
# against some 70 of H4 with a 1 cm margin (tests/test_trial.cpp, FourSegmentsReachIntoTheCup).
# The geometry came from a search over two posts around a ball (the lattices above as the judge).
# The ball is static, as if hung in the V: a hit, not a catch from the air.
# Units: m, s, kg, deg.
name: finger4_cup
description: A ball held in a V between two posts at the edge of reach; only a palm and a finger bending twice touch it.
limb:
  include: ../limbs/finger4.yaml
  initial: {shoulder: -60, elbow: 100, wrist: 0, fingers: [0]}
world:
  gravity: 9.81
  ground_z: -1.0
  duration: 1.0
  physics_rate: 1000
  control_rate: 100
objects:
  - name: ball
    role: target
    shape: {type: sphere, radius: 0.02}
    motion: {type: static, position: [0.594, 0.096]}
    mass: 0.05
  - name: left_post
    role: obstacle
    shape: {type: box, size: [0.02, 0.121]}
    motion: {type: static, position: [0.564, 0.071], angle: 28.1}
  - name: right_post
    role: obstacle
    shape: {type: box, size: [0.02, 0.122]}
    motion: {type: static, position: [0.654, 0.082], angle: 170.0}
