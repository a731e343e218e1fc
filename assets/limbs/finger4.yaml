# A 4-segment limb: the reference arm with its hand split into a palm and one finger (the same
# 0.12 m and 0.25 kg in all). Lengths m, angles deg, speeds m/s. Include with
# `limb: {include: ../limbs/finger4.yaml}` from a scenario; the handspace is H4 (the wrist, the wrist angle and the knuckle).
upper_arm: 0.30            # m
forearm: 0.30              # m (1 a.u.)
hand: 0.07                 # m: the palm, from the wrist to the knuckle
fingers:                   # the segments beyond the hand, base to tip
  - {length: 0.05, limits: [-90, 90], gamma0: 0.05, mass: 0.1, torque_limit: 4}
radius: 0.015              # m, capsule radius of every segment
shoulder_limits: [-180, 180]
shoulder_continuous: false
elbow_limits: [0, 180]
wrist_limits: [-60, 60]
initial: {shoulder: -60, elbow: 100, wrist: 0, fingers: [0]}   # deg
wrist_speed: 1.5           # c of eq. (17), m/s
gamma0: 0.05               # the wrist's γ0, m²/rad²
mass: [1.2, 0.8, 0.15]     # kg: upper arm, forearm, palm (the finger's is in its entry)
torque_limit: [80, 50, 8]  # N·m: shoulder, elbow, wrist
joint_damping: 0.0
motor_kp: 0.3
motor_kd: 1.0
