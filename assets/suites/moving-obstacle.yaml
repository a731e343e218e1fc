# A moving obstacle: an upright kinematic bar slides from left to right between the limb and a
# falling ball, crossing the limb's way while it reaches. Probes planning around an obstacle whose
# extended image moves through the handspace: the bar's start, height, length and speed decide
# whether it blocks the early contact (then the hand must wait for it to pass or go around it) or
# passes harmlessly; a controller that ignores it collides. Base: ../scenarios/moving_bar.yaml.
suite: moving-obstacle
description: An upright bar slides across the limb's way at 0.8-2 m/s while a ball falls beyond it.
base: ../scenarios/moving_bar.yaml
trials: 200
vary:
  objects.ball.motion.position: {uniform: [[0.45, 0.45], [0.70, 0.75]]}  # m
  objects.bar.motion.position: {uniform: [[0.00, 0.10], [0.35, 0.40]]}   # m: bar centre at t = 0
  objects.bar.motion.velocity: {uniform: [[0.8, -0.2], [2.0, 0.2]]}      # m/s
  objects.bar.shape.size: {uniform: [[0.02, 0.20], [0.02, 0.40]]}        # m: 2 cm wide, 20-40 cm long
  limb.initial.shoulder: {uniform: [-75, -45]}                           # deg
