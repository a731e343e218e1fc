# The paper's Fig. 4A: a bar hides the falling ball, so that only a wrist that bends can reach it.
#
# Geometry (chosen with the planner, see README "Figure scenarios"): a 1 cm bar at x = 0.45 m hangs
# from above the limb's reach down to z = -0.05 m; the 3 cm ball falls from rest at (0.505, 0.50) m,
# 2 cm behind the bar, and is out of play once its centre is below z = 0.03 m (t ≈ 0.31 s).
# The limb starts below, clear of the bar (shoulder -75°, elbow 110°). The hand can only reach the
# ball around the bar's lower end: a rigid wrist (H2) needs the ball to have fallen to z ≈ 0.00 m
# (3 cm below the loss line), while a wrist bent towards +60° hooks around the end and meets it
# from z ≈ 0.09 m (6 cm above the loss line, t ≈ 0.29 s, ~20 ms before the loss). The contrast is
# geometric — no waiting or re-planning lets the rigid wrist reach higher — so it holds in closed
# loop. The map built at t = 0 has no effective target at all: from this start the front passes
# the hook region before the ball gets there (the causality principle: effective objects form only
# on the front). The limb holds still and the controller looks again; the maps of t = 0.04–0.14 s
# have the H3 target (Fig. 4B): `limbwave map --at 0.06`.
# The first version of this geometry left the hand 0.1 mm from the bar at the start and the rigid wrist
# only 8 ms short.
# Units: m, s, kg, deg.
name: fig4_hidden_ball
description: A ball falls 2 cm behind a bar that ends at z = -0.05 m; only a bending wrist hooks around the end before the ball is out of play.
limb:
  include: ../limbs/default.yaml
  initial: {shoulder: -75, elbow: 110, wrist: 0}
world:
  gravity: 9.81
  ground_z: -1.0
  duration: 0.5
  physics_rate: 1000
  control_rate: 100
objects:
  - name: ball
    role: target
    shape: {type: sphere, radius: 0.03}
    motion: {type: dynamic, position: [0.505, 0.50], velocity: [0, 0]}
    mass: 0.05
    restitution: 0.3
    lost_below: 0.03       # m: the net line; below it the ball is out of play
  - name: bar
    role: obstacle
    shape: {type: box, size: [0.01, 1.35]}      # 1 cm × 1.35 m: z from -0.05 to 1.30
    motion: {type: static, position: [0.45, 0.625]}
planner:
  space: H3
