# TUNING suite: for tuning baselines and planner settings (gains, margins, re-plan periods) ONLY.
# Evaluation suites (free-fall, hidden-ball, thrown, moving-obstacle, two-balls) must NOT be used
# for tuning: a controller tuned on the draws it is scored on reports an optimistic catch rate.
# This is a mixture of the same five families with different ranges (shifted, partly overlapping)
# and, because draws are seeded by the suite name, different draws for any campaign seed. Tune on
# this suite (any --seed), then report on the evaluation suites with a fresh --seed.
suite: tuning
description: Tuning-only mixture of the five families with their own ranges; never report these numbers.
trials: 300
components:
  - name: drop
    weight: 2
    base: ../scenarios/fig2_falling_ball.yaml
    vary:
      objects.ball.motion.position: {uniform: [[0.30, 0.20], [0.75, 0.70]]}
      objects.ball.lost_below: {uniform: [-0.15, 0.10]}
      limb.initial.shoulder: {uniform: [-90, -30]}
      limb.initial.elbow: {uniform: [80, 150]}
      world.duration: 0.7
  - name: hidden
    weight: 1
    base: ../scenarios/fig4_hidden_ball.yaml
    vary:
      objects.ball.motion.position: {uniform: [[0.505, 0.42], [0.525, 0.62]]}
      objects.bar.motion.position: {uniform: [[0.450, 0.625], [0.460, 0.625]]}
      objects.bar.shape.size: {uniform: [[0.01, 1.30], [0.01, 1.38]]}
      limb.initial.shoulder: {uniform: [-78, -72]}
  - name: throw
    weight: 1
    base: ../scenarios/fig2_falling_ball.yaml
    vary:
      objects.ball.motion.position: {uniform: [[-0.85, 0.05], [-0.60, 0.45]]}
      objects.ball.motion.velocity: {uniform: [[1.2, 0.0], [3.0, 2.5]]}
      objects.ball.lost_below: -0.10
      limb.initial.shoulder: {uniform: [-90, -30]}
      world.duration: 1.2
  - name: moving-bar
    weight: 1
    base: ../scenarios/moving_bar.yaml
    vary:
      objects.ball.motion.position: {uniform: [[0.48, 0.50], [0.68, 0.72]]}
      objects.bar.motion.position: {uniform: [[0.05, 0.15], [0.30, 0.35]]}
      objects.bar.motion.velocity: {uniform: [[1.0, -0.1], [1.8, 0.1]]}
  - name: two-balls
    weight: 1
    base: ../scenarios/two_balls.yaml
    vary:
      objects.ball.motion.position: {uniform: [[0.45, 0.58], [0.68, 0.78]]}
      objects.other.motion.position: {uniform: [[0.35, 0.25], [0.60, 0.46]]}
      objects.other.motion.velocity: {normal: [[0, 0], [0.1, 0.1]], clip: [[-0.2, -0.2], [0.2, 0.2]]}
