# Fig. 4 family: a ball falls just behind a vertical bar hanging from above the limb's reach, so the
# hand can reach it only around the bar's lower end before the ball drops below the net line
# (z = 0.03 m). Probes the bending wrist: a wrist bent towards its +60 deg limit hooks around the
# bar's end and meets the ball above the line, while a rigid wrist (H2) reaches that high only when
# the end is close to the line (see the comments in ../scenarios/fig4_hidden_ball.yaml). The ranges
# keep the figure's geometry around that edge: the ball 1-4 cm behind the bar's face, dropped
# from 0.40-0.65 m; the bar's end 4.5-10.5 cm below the net line; the start pose below and clear of
# the bar. With gcm-h2, ends above z ≈ -0.025 m were caught and lower ones missed (about 1/3 caught),
# while gcm-h3 caught every draw tried: the suite measures the wrist's benefit and where it sets in.
suite: hidden-ball
description: A ball falls 1-4 cm behind a bar whose end is below the net line; only a bending wrist hooks around it in time.
base: ../scenarios/fig4_hidden_ball.yaml
trials: 200
vary:
  objects.ball.motion.position: {uniform: [[0.500, 0.40], [0.520, 0.65]]}   # m: x behind the bar, drop height
  objects.bar.motion.position: {uniform: [[0.445, 0.625], [0.455, 0.625]]}  # m: bar centre x (z fixed)
  objects.bar.shape.size: {uniform: [[0.01, 1.28], [0.01, 1.40]]}           # m: length → its end at z = -0.075..-0.015
  limb.initial.shoulder: {uniform: [-80, -70]}                              # deg
  limb.initial.elbow: {uniform: [104, 116]}                                 # deg
