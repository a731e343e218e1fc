# The paper's Fig. 4A: the ball is reachable for a while, then hides behind a bar. Only a wrist
# that bends (H3) can reach it in time; the rigid wrist (H2) cannot.
#
# Geometry (chosen with the planner itself, see README "Figure scenarios"): the limb starts folded
# up (shoulder 0°, elbow 60°: wrist at (0.15, 0.26) m). A 1 cm bar at x = 0.42 m rises from below
# the limb's reach to z = 0.22 m; the 3 cm ball falls from rest at (0.485, 0.90) m, 3 cm to the
# right of the bar, and is hidden behind it once its centre is below the bar's top (t ≈ 0.36 s;
# it is lost below z = 0.0 m at t ≈ 0.43 s). The bending wrist meets it over the bar's top at
# t ≈ 0.27 s (α ≈ 20–50°), ~0.09 s before it hides; the rigid wrist finds no collision-free
# contact for this geometry, nor with the bar top 4 cm lower or 1 cm less margin (the contrast
# has margins, not knife edges). The DESIGN.md geometry (bar hiding the lower fall, limb starting
# under the bar's end) left the hand 0.1 mm from the bar at the start and the rigid wrist only
# 8 ms short, which physics cannot tell apart.
# Units: m, s, kg, deg.
name: fig4_hidden_ball
description: A ball falls just beyond a bar that hides it below z = 0.22 m; only a bending wrist reaches over the bar in time.
limb:
  include: ../limbs/default.yaml
  initial: {shoulder: 0, elbow: 60, wrist: 0}
world:
  gravity: 9.81
  ground_z: -1.0
  duration: 0.6
  physics_rate: 1000
  control_rate: 100
objects:
  - name: ball
    role: target
    shape: {type: sphere, radius: 0.03}
    motion: {type: dynamic, position: [0.485, 0.90], velocity: [0, 0]}
    mass: 0.05
    restitution: 0.3
    lost_below: 0.0        # m: behind the bar and out of play
  - name: bar
    role: obstacle
    shape: {type: box, size: [0.01, 1.17]}      # 1 cm × 1.17 m: z from -0.95 to 0.22
    motion: {type: static, position: [0.42, -0.365]}
planner:
  space: H3
