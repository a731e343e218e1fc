# A 2-segment limb: the reference arm without a hand; its tip is the wrist and its handspace H2
# the wrist's plane. Lengths m, angles deg. Include with `limb: {include: ../limbs/arm2.yaml}` from a scenario.
upper_arm: 0.30            # m
forearm: 0.30              # m (1 a.u.)
hand: 0                    # no hand: 2 segments, no wrist joint
radius: 0.015              # m
shoulder_limits: [-180, 180]
shoulder_continuous: false
elbow_limits: [0, 180]
initial: {shoulder: -60, elbow: 100}   # deg
wrist_speed: 1.5           # m/s
mass: [1.2, 0.8]           # kg: upper arm, forearm
torque_limit: [80, 50]     # N·m: shoulder, elbow
joint_damping: 0.0
motor_kp: 0.3
motor_kd: 1.0
