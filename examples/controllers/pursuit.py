#!/usr/bin/env python3
"""Another law, to start your own from: steer for a point on the reference a little
ahead, at the reference's speed plus a pull on the distance to it. About 20 lines of
control; tracksim does the rest (the robot, the link, the laser, the avoider, the log).

    tracksim run lab --plant physics --tracker external \
        --controller "python3 examples/controllers/pursuit.py"

Gains from `[tracker.external.params]`: `k` (1/s, default 1.0), `w_max` (rad/s, 1.7).
"""

import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))
from tracksim_controller import Controller  # noqa: E402


class Pursuit(Controller):
    name = "pursuit.py"

    def hello(self, msg):
        self.k = float(msg["params"].get("k", 1.0))
        self.w_max = float(msg["params"].get("w_max", 1.7))

    def step(self, obs):
        pose, goal = obs["pose"], obs["reference_next"]
        dx, dy = goal["x"] - pose["x"], goal["y"] - pose["y"]
        distance = math.hypot(dx, dy)
        bearing = math.atan2(dy, dx) - pose["theta"]
        bearing = math.atan2(math.sin(bearing), math.cos(bearing))
        v = max(0.0, (obs["reference"]["v"] + self.k * distance) * math.cos(bearing))
        w = max(-self.w_max, min(self.w_max, 2.0 * self.k * bearing))
        return v, w, {"distance": distance, "bearing": bearing}


if __name__ == "__main__":
    Pursuit().run()
