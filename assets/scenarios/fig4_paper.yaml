# The paper's Fig. 4 as drawn: the ball is reachable for a while, then hides behind a bar; only a
# wrist that bends can reach it in that while.
#
# Geometry (chosen with the planner from static-ball scans and a sweep of throws; see the report):
# a 1 cm bar stands at x = 0.50 m from the ground up to z = 0.26 m. The 3 cm ball is tossed from
# (0.76, 0.241) m, beyond reach, with (-1.0, 0.981) m/s: it peaks at (0.66, 0.29) m at t = 0.10 s,
# 3 cm above the bar's top and 16 cm behind it, and drops behind the bar; it is out of play once
# its centre is below z = 0.23 m (t ≈ 0.211 s, x ≈ 0.55 m, 3 cm below the top and 1.4 cm short of
# touching the bar). The limb starts in front of the bar, upper arm along +x, forearm and hand
# straight up (shoulder 0°, elbow 90°, wrist at α* = 0). The hand reaches the ball only over the
# bar's top: the forearm rises steeply past the top and the wrist bends down (α → about -35°) so
# the hand hooks over it, horizontal, onto the ball (t ≈ 0.15 s, 60 ms before the loss). A rigid
# wrist (H2) can only point its hand along the forearm: lines that clear the top reach behind the
# bar only above z ≈ 0.30–0.32 m at x = 0.58–0.62 m, and not at all near the peak at x = 0.66 m,
# so the ball's path never enters what H2 can touch. The contrast is geometric — no waiting or
# re-planning helps gcm-h2 — and the map built at t = 0 already has the H3 target (Fig. 4B),
# with no target in H2. It holds for tosses moved by ±1 cm in x and z.
# Units: m, s, kg, deg.
name: fig4_paper
description: A ball tossed behind a standing bar is reachable only over the bar's top, by a wrist that bends down, before it hides behind the bar.
limb:
  include: ../limbs/default.yaml
  initial: {shoulder: 0, elbow: 90, wrist: 0}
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
    motion: {type: dynamic, position: [0.76, 0.241], velocity: [-1.0, 0.981]}
    mass: 0.05
    restitution: 0.3
    lost_below: 0.23       # m: behind the bar, 3 cm below its top; below it the ball is out of play
  - name: bar
    role: obstacle
    shape: {type: box, size: [0.01, 1.26]}      # 1 cm × 1.26 m: z from -1.00 (ground) to 0.26
    motion: {type: static, position: [0.50, -0.37]}
planner:
  space: H3
