# Fig. 2 family: a ball dropped at rest somewhere above the limb's reach, the limb starting from a
# random pose below it. Probes plain interception: how far out and how late the hand can meet a
# falling ball before it leaves play (a loss line at z = -0.10..0.15 m; -0.05 m in the figure), with no
# obstacle.
# Drops near the outer edge of the reach (x -> 0.70 m) or from low heights (little time) are the
# hard cases; drops close in and high are easy.
suite: free-fall
description: A 3 cm ball dropped at rest from a random point above the limb, random start pose.
base: ../scenarios/fig2_falling_ball.yaml
trials: 200
vary:
  objects.ball.motion.position: {uniform: [[0.20, 0.10], [0.80, 0.80]]}   # m: x, z of the drop
  limb.initial.shoulder: {uniform: [-85, -35]}                            # deg
  limb.initial.elbow: {uniform: [70, 140]}                                # deg (interior; 180 = straight)
  limb.initial.wrist: {uniform: [-30, 30]}                                # deg
  objects.ball.lost_below: {uniform: [-0.10, 0.15]}                       # m: the loss line (less time when high)
  world.duration: 0.7                                                     # s: the ball is lost by then
