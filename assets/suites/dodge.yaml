# Dodge: a stone (a dynamic ball to avoid) falls onto the resting limb and a dart (a kinematic bar)
# flies leftwards across the workspace, before, during or after the target ball's window. Probes
# threat awareness and waiting: a controller that holds still until the target is reachable is
# hit by the stone; one that goes straight for the ball meets the dart; the catch needs stepping
# aside, letting the dart pass, then reaching. The stone starts 3-38 cm above the limb's line
# (it lands at 0.1-0.3 s, before or during the window); the target is dropped from 0.75-1.05 m
# (within reach from ≈ 0.3-0.45 s); the dart crosses x = 0.4 m at ≈ 0.2-0.9 s, 5-45 cm above the
# shoulder (never at its height, where no pose avoids it). Base: ../scenarios/dodge.yaml.
suite: dodge
description: A stone falls on the resting limb and a dart flies across around the target ball's window; step aside, then catch.
base: ../scenarios/dodge.yaml
trials: 200
vary:
  objects.ball.motion.position: {uniform: [[0.40, 0.75], [0.65, 1.05]]}   # m: the target
  objects.stone.motion.position: {uniform: [[0.15, -0.05], [0.50, 0.30]]} # m: above the upper arm or forearm
  objects.stone.shape.radius: {choice: [0.03, 0.035, 0.045]}              # m
  objects.dart.motion.position: {uniform: [[0.90, 0.05], [1.50, 0.45]]}   # m: dart centre at t = 0
  objects.dart.motion.velocity: {uniform: [[-2.5, -0.1], [-1.2, 0.1]]}    # m/s
  limb.initial.shoulder: {uniform: [-75, -45]}                            # deg
