# Thrown balls: lobs (a high arc) and flat throws (fast, nearly level) launched from outside the
# limb's reach, from the left or the right, that cross the workspace. Probes interception of a
# ball with a non-zero initial velocity: the target's image sweeps through the handspace fast and
# sideways instead of falling straight down, so the planner has to pick a contact on a moving
# front, and the upper arm and forearm are in the ball's way more often than in a drop (collided).
# A mixture: each trial is one of the four throw kinds, with equal weight.
suite: thrown
description: Lobs and flat throws from either side across the workspace (initial speed 2-4.5 m/s).
trials: 200
components:
  - name: lob-left
    weight: 1
    base: ../scenarios/fig2_falling_ball.yaml
    vary:
      objects.ball.motion.position: {uniform: [[-0.80, 0.00], [-0.55, 0.30]]}  # m
      objects.ball.motion.velocity: {uniform: [[0.9, 2.0], [1.6, 3.0]]}        # m/s: peak 0.2-0.46 m above the start
      objects.ball.lost_below: -0.10
      limb.initial.shoulder: {uniform: [-100, -20]}
      limb.initial.elbow: {uniform: [60, 150]}
      world.duration: 1.2
  - name: flat-left
    weight: 1
    base: ../scenarios/fig2_falling_ball.yaml
    vary:
      objects.ball.motion.position: {uniform: [[-0.90, 0.20], [-0.65, 0.60]]}
      objects.ball.motion.velocity: {uniform: [[2.5, -0.5], [4.5, 0.5]]}
      objects.ball.lost_below: -0.10
      limb.initial.shoulder: {uniform: [-100, -20]}
      limb.initial.elbow: {uniform: [60, 150]}
      world.duration: 1.2
  - name: lob-right
    weight: 1
    base: ../scenarios/fig2_falling_ball.yaml
    vary:
      objects.ball.motion.position: {uniform: [[0.85, 0.00], [1.10, 0.30]]}
      objects.ball.motion.velocity: {uniform: [[-1.6, 2.0], [-0.9, 3.0]]}
      objects.ball.lost_below: -0.10
      limb.initial.shoulder: {uniform: [-100, -20]}
      limb.initial.elbow: {uniform: [60, 150]}
      world.duration: 1.2
  - name: flat-right
    weight: 1
    base: ../scenarios/fig2_falling_ball.yaml
    vary:
      objects.ball.motion.position: {uniform: [[0.90, 0.20], [1.15, 0.60]]}
      objects.ball.motion.velocity: {uniform: [[-4.5, -0.5], [-2.5, 0.5]]}
      objects.ball.lost_below: -0.10
      limb.initial.shoulder: {uniform: [-100, -20]}
      limb.initial.elbow: {uniform: [60, 150]}
      world.duration: 1.2
