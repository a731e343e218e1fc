"""An example limbwave controller in Python: reach for where the target will be.

    limbwave run --scenario assets/scenarios/fig2_falling_ball.yaml --controller python \
        --config '{"class": "policies.intercept.Intercept", "path": "benchmarks"}'

Every tick it predicts the first visible target ballistically and picks the earliest instant (up to
`horizon` seconds ahead) at which the ball will be within the hand's reach; it puts the wrist one
hand length (plus the ball's radius) short of that point on the line from the shoulder,
solves the two-link inverse kinematics on the side the elbow already bends to, and points the hand
at the ball within the wrist's limits. No obstacle avoidance: a baseline to beat, and a template.
Conventions (as the scene dict states them): q = [shoulder (absolute), elbow (interior, pi =
straight), wrist (relative)]; the forearm's direction is shoulder + pi - elbow.
"""
import math


class Intercept:
    def __init__(self, horizon=1.0, margin=0.02):
        self.horizon = float(horizon)
        self.margin = float(margin)

    def reset(self, scene):
        limb = scene["limb"]
        # Per-segment lists, base to tip: upper arm, forearm, hand (one joint at each segment's base).
        if limb["segments"] != 3:
            raise ValueError("Intercept drives a 3-segment limb (upper arm, forearm, hand), got %d segments" % limb["segments"])
        self.l1, self.l2, self.lh = limb["length"]
        self.elbow_lim = (limb["limits"][1]["lo"], limb["limits"][1]["hi"])
        self.wrist_lim = (limb["limits"][2]["lo"], limb["limits"][2]["hi"])
        self.g = scene["world"]["gravity"]
        self.radius = {i: o["shape"].get("radius", 0.0) for i, o in enumerate(scene["objects"])}
        self.hold = list(scene["initial"])

    def step(self, obs):
        target = next((o for o in obs["objects"] if o["role"] == "target" and o["visible"]), None)
        if target is None:
            return {"q": self.hold}
        (px, pz), (vx, vz) = target["position"], target["velocity"]
        r = self.radius.get(target["id"], 0.0)
        reach_max = self.l1 + self.l2 + self.lh + r - self.margin
        bx, bz = px, pz
        for k in range(int(self.horizon / 0.005) + 1):  # the earliest reachable instant, 5 ms steps
            dt = 0.005 * k
            bx, bz = px + vx * dt, pz + vz * dt - 0.5 * self.g * dt * dt
            if math.hypot(bx, bz) <= reach_max:
                break
        d = math.hypot(bx, bz)
        if d < 1e-6:
            return {"q": self.hold}
        ux, uz = bx / d, bz / d
        reach = d - self.lh - r
        lo, hi = abs(self.l1 - self.l2) + 1e-3, self.l1 + self.l2 - 1e-3
        reach = min(max(reach, lo), hi)
        wx, wz = ux * reach, uz * reach
        # Law of cosines: the interior elbow angle for this wrist distance.
        c = (self.l1 ** 2 + self.l2 ** 2 - reach ** 2) / (2 * self.l1 * self.l2)
        elbow = math.acos(max(-1.0, min(1.0, c)))
        elbow = min(max(elbow, self.elbow_lim[0]), self.elbow_lim[1])
        # The elbow bends to the side it bends to now (sign of the relative angle pi - elbow).
        side = 1.0 if math.sin(math.pi - obs["q"][1]) >= 0 else -1.0
        phi = side * (math.pi - elbow)
        shoulder = math.atan2(wz, wx) - math.atan2(self.l2 * math.sin(phi), self.l1 + self.l2 * math.cos(phi))
        forearm = shoulder + phi
        wrist = math.atan2(math.sin(math.atan2(uz, ux) - forearm), math.cos(math.atan2(uz, ux) - forearm))
        wrist = min(max(wrist, self.wrist_lim[0]), self.wrist_lim[1])
        return {"q": [shoulder, elbow, wrist]}
