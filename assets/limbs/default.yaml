# The reference limb (README.md, "Conventions and outcomes"): a human-like arm, ρ = 1, h = 0.4 (a.u.).
# Lengths m, angles deg, speeds m/s. Included by scenarios with `limb: {include: ...}`.
upper_arm: 0.30            # m (ρ·l)
forearm: 0.30              # m (l = 1 a.u.; the planner's unit length)
hand: 0.12                 # m (h·l)
radius: 0.015              # m, capsule radius of every segment
shoulder_limits: [-180, 180]   # deg; the wrap is a cut unless shoulder_continuous
shoulder_continuous: false
elbow_limits: [0, 180]         # deg, interior angle θ (180 = straight)
wrist_limits: [-60, 60]        # deg, J = [α_min, α_max]
initial: {shoulder: -60, elbow: 100, wrist: 0}   # deg
wrist_speed: 1.5           # c of eq. (17), m/s
gamma0: 0.05               # γ0 of eq. (17), m²/rad²: the wrist alone turns at c/√γ0 ≈ 6.7 rad/s
mass: [1.2, 0.8, 0.25]     # kg: upper arm, forearm, hand
torque_limit: [80, 50, 8]  # N·m: shoulder, elbow, wrist
joint_damping: 0.0
motor_kp: 0.3              # fraction of the position error a motor removes per physics step
motor_kd: 1.0              # velocity-target gain
