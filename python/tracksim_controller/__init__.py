"""A tracksim controller in pure Python: protocol v1 over stdin and stdout.

tracksim runs the controller as a child process and talks to it in lockstep, one JSON
object a line:

    tracksim -> controller   {"type": "hello", ...}     the controller answers {"type": "ready"}
    each sampling instant    {"type": "step", ...}      the controller answers {"v": V, "w": W}
    at the end               {"type": "end", ...}       the controller exits

Subclass `Controller`, override `step` (and `hello`, `end` if you need them), and call
`run()`. Numbers arrive as the shortest decimals that read back to tracksim's doubles, so
Python sees exactly the values a built-in Rust tracker sees.
"""

import json
import sys

__all__ = ["Controller", "PROTOCOL"]

#: The protocol version this client speaks.
PROTOCOL = 1


class Controller:
    """A tracking controller. Override `step`; `hello` and `end` are optional."""

    #: The name the controller gives itself in its `ready` (tracksim logs its quantities
    #: under the tracker's name all the same).
    name = None

    def hello(self, msg):
        """The run's first message: `world`, `seed`, `to` (s), `pose_source`, `params`
        (your table, untouched), `robot` (`track_m`, `wheel_radius_m`), `laser` (or
        None)."""

    def step(self, obs):
        """The command for sampling instant n.

        `obs` holds `tick`, `t` (s), `pose` (`x`, `y`, `theta`: the pose you are given),
        `reference` (`x`, `y`, `heading`, `v`, `w` at nTo), `reference_next` (`x`, `y` at
        (n+1)To), `final_heading` (`theta_f`, `epsilon`, or None) and, if you asked for
        scans, `scan` at instants with a fresh one.

        Return `(v, w)`, `(v, w, diagnostics)` with `diagnostics` a dict of numbers
        (logged under your tracker's name), or a dict with `v`, `w` and any of `aim`
        (`{"x", "y"}`: the point you steer for), `finishing` (bool) and `diagnostics`.
        """
        raise NotImplementedError("a Controller must implement step(obs)")

    def end(self, msg):
        """The run is over: `status` is "pass" or "fail". The process exits after this."""

    def run(self, stdin=None, stdout=None):
        """Answers tracksim until it says `end` or closes stdin."""
        stdin = stdin or sys.stdin
        stdout = stdout or sys.stdout
        for line in stdin:
            msg = json.loads(line)
            kind = msg.get("type")
            if kind == "hello":
                if msg.get("protocol") != PROTOCOL:
                    raise RuntimeError("tracksim speaks protocol %r, this client %d"
                                       % (msg.get("protocol"), PROTOCOL))
                self.hello(msg)
                ready = {"type": "ready"}
                if self.name:
                    ready["name"] = self.name
                _send(stdout, ready)
            elif kind == "step":
                _send(stdout, _reply(self.step(msg)))
            elif kind == "end":
                self.end(msg)
                return


def _reply(answer):
    if isinstance(answer, dict):
        return answer
    if len(answer) == 2:
        v, w = answer
        return {"v": v, "w": w}
    v, w, diagnostics = answer
    return {"v": v, "w": w, "diagnostics": diagnostics}


def _send(stdout, obj):
    # repr() of a float is its shortest round-trip decimal, as serde_json writes; JSON
    # has no NaN, so a bad number is refused here rather than by tracksim's parser.
    stdout.write(json.dumps(obj, allow_nan=False, separators=(",", ":")))
    stdout.write("\n")
    stdout.flush()
