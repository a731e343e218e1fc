# Two balls: a target and a second ball to avoid (role obstacle, dynamic), dropped together with
# the obstacle below the target, often between it and the limb. Probes target selection among
# several moving objects: the hand must touch only the target, so the early contacts near the
# obstacle are forbidden and the planner must reach round it or later; the obstacle gets a small
# random throw (a clipped normal velocity) so the two do not simply fall in lockstep. The two
# regions are 10 cm apart in height at least, so the balls never start overlapping.
# Base: ../scenarios/two_balls.yaml.
suite: two-balls
description: A target ball and a ball to avoid below it fall together; touch only the target.
base: ../scenarios/two_balls.yaml
trials: 200
vary:
  objects.ball.motion.position: {uniform: [[0.40, 0.55], [0.70, 0.80]]}   # m: the target
  objects.other.motion.position: {uniform: [[0.30, 0.20], [0.65, 0.45]]}  # m: the obstacle, below it
  objects.other.motion.velocity: {normal: [[0, 0], [0.15, 0.15]], clip: [[-0.3, -0.3], [0.3, 0.3]]}  # m/s
  objects.other.shape.radius: {choice: [0.03, 0.04, 0.05]}                # m
  limb.initial.shoulder: {uniform: [-75, -45]}                            # deg
