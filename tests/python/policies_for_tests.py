"""Policies the tests run through the `python` controller."""


class Raises:
    def step(self, obs):
        if obs["t"] > 0.05:
            raise RuntimeError("failing on purpose at t = %.2f" % obs["t"])
        return [0.0, 1.5, 0.0]


class NotANumber:
    def step(self, obs):
        return {"q": [0.0, float("nan"), 0.0]}


class RaisesInReset:
    def reset(self, scene):
        raise KeyError("no_such_key")

    def step(self, obs):
        return obs["q"]
