#!/usr/bin/env python3
"""The paper's controller (Scaglia et al. 2010, PAPER.md steps 1-5) as an external
controller: a line-by-line port of tracksim's src/control/lic.rs, in the same forms, so
that it gives the built-in `scaglia2010`'s commands to the last bit or so.

Run it from tracksim:

    tracksim run circle --tracker external --controller "python3 examples/controllers/scaglia2010.py"

Its gains are the world's `[tracker]` kx, ky, ktheta (the `gains` of `hello`), as the
built-in tracker's are; the controller's `params` (`[tracker.external.params] kx = 0.5`)
override them.
"""

import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))
from tracksim_controller import Controller  # noqa: E402

TAU = 2.0 * math.pi
# Below this |delta| (1 nm) the step is the paper's delta = 0 case (lic.rs STANDSTILL_M).
STANDSTILL_M = 1e-9


def round_half_away(x):
    """Rust's f64::round: to the nearest integer, halves away from zero (Python's round
    takes halves to even)."""
    r = math.floor(abs(x))
    if abs(x) - r >= 0.5:
        r += 1.0
    return math.copysign(r, x)


def wrap_to_pi(angle):
    """pose.rs wrap_to_pi: into (-pi, pi]."""
    wrapped = angle - TAU * round_half_away(angle / TAU)
    return wrapped + TAU if wrapped <= -math.pi else wrapped


def nearest_branch(angle, near):
    """pose.rs nearest_branch: the representative of angle (mod 2 pi) nearest to near."""
    return near + wrap_to_pi(angle - near)


def sinc(u):
    """pose.rs sinc: sin(u)/u, 1 - u^2/6 below 1e-4."""
    return 1.0 - u * u / 6.0 if abs(u) < 1e-4 else math.sin(u) / u


def arc_end_heading(theta, dx, dy):
    """Step 2: the end heading of the arc from (x, y) at theta through (x+dx, y+dy)."""
    dist = math.hypot(dx, dy)
    if dist < STANDSTILL_M:
        return theta
    ux, uy = dx / dist, dy / dist
    sin_t, cos_t = math.sin(theta), math.cos(theta)
    curvature_dist = 2.0 * (uy * cos_t - ux * sin_t)
    raw = math.atan2(curvature_dist * ux + sin_t, -curvature_dist * uy + cos_t)
    return nearest_branch(raw, theta)


def least_squares_speed(theta, theta_ez, dx, dy, to):
    """Step 4: the least-squares speed along the arc from theta to theta_ez."""
    half = 0.5 * (theta_ez - theta)
    mid = theta + half
    along = dx * math.cos(mid) + dy * math.sin(mid)
    arc_over_chord = 1.0 / sinc(half)
    return arc_over_chord * along / to


class Scaglia2010(Controller):
    name = "scaglia2010.py"

    def hello(self, msg):
        params, gains = msg["params"], msg["gains"]
        self.kx = float(params.get("kx", gains["kx"]))
        self.ky = float(params.get("ky", gains["ky"]))
        self.ktheta = float(params.get("ktheta", gains["ktheta"]))
        self.to = msg["to"]
        self.theta_ez_prev = None

    def step(self, obs):
        kx, ky, ktheta, to = self.kx, self.ky, self.ktheta, self.to
        x, y, theta = obs["pose"]["x"], obs["pose"]["y"], obs["pose"]["theta"]
        ref_x, ref_y = obs["reference"]["x"], obs["reference"]["y"]
        nx, ny = obs["reference_next"]["x"], obs["reference_next"]["y"]

        # Step 1: desired next position, errors decaying by kx, ky per step.
        xd = nx - kx * (ref_x - x)
        yd = ny - ky * (ref_y - y)
        dx, dy = xd - x, yd - y

        # Step 2: the heading that makes the arc pass through (xd, yd).
        theta_ez = arc_end_heading(theta, dx, dy)
        v = least_squares_speed(theta, theta_ez, dx, dy, to)

        # Step 5: near a fixed target, turn to theta_f instead.
        finishing = False
        fh = obs["final_heading"]
        if fh is not None:
            ex, ey = ref_x - x, ref_y - y
            error = math.sqrt(ex * ex + ey * ey)
            if error + to * abs(v) <= fh["epsilon"]:
                theta_ez = nearest_branch(fh["theta_f"], theta)
                v = least_squares_speed(theta, theta_ez, dx, dy, to)
                finishing = True

        # Step 3: heading error decaying by ktheta.
        prev = theta if self.theta_ez_prev is None else self.theta_ez_prev
        theta_d = theta_ez - ktheta * wrap_to_pi(prev - theta)

        # Step 4: the angular speed that reaches theta_d in one step.
        w = (theta_d - theta) / to
        self.theta_ez_prev = theta_ez
        return {
            "v": v,
            "w": w,
            "aim": {"x": xd, "y": yd},
            "finishing": finishing,
            "diagnostics": {"xd": xd, "yd": yd, "theta_ez": theta_ez, "theta_d": theta_d},
        }


if __name__ == "__main__":
    Scaglia2010().run()
