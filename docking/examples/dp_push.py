"""An unberthing method in one file: DP on the reset reference plus a push off every wall.

From the departure on, the thesis controller asks the scenario's method for its force: here the
DP output (the thesis's PID on the reference reset off the quay at departure; with ``dp_active``
False the supervisor holds its integrator) plus ``PUSH`` newtons straight away from each wall, for
``PUSH_TIME`` seconds after the departure; then the DP output alone. No hand-over: the vessel is
kept at the reset point. In calm water (``s1_unb1_reset05``) it clears 2.6 s later than UNB1,
whose integrator keeps running: an example of the hooks, not a better method. Used by ``docs/own-controller.md`` (*Your own unberthing
method*) and importable by worker processes as
``unberthing.method = "docking.examples.dp_push:DP_PUSH"``.
"""

import math

from docking import registry
from docking.unberthing import UnberthingMethod

#: Push off each wall [N] (model scale; assumed: 10 % of the cs3's 10 N thrust limit).
PUSH = 1.0
#: How long the push lasts after the departure [s] (assumed: about the thesis's clear times).
PUSH_TIME = 20.0


class DPPush(UnberthingMethod):
    """The DP output plus ``PUSH`` N off every wall for ``PUSH_TIME`` s after the departure."""

    name = "DP_PUSH"
    modes = ("DP push",)          # the mode names from departure on (plots, RunResult.modes)
    dp_active = False             # force() gives the command (the DP output is its argument dp)

    def force(self, ctrl, xl, ul, dp):
        # ul: the plant's output (docking.PLANT_OUTPUT order): ul[2] heading, ul[6] time
        # ctrl.walls: one (N0, E0, cos beta, sin beta, beta) per wall, beta pointing into the wall
        # ctrl.departure_time: when the departure was due [s] (None: the quay time rule)
        t_dep = ctrl.departure_time if ctrl.departure_time is not None else 0.0
        if ul[6] - t_dep > PUSH_TIME:
            return dp
        fn = fe = 0.0
        for (_n0, _e0, cb, sb, _beta) in ctrl.walls:
            fn -= PUSH * cb
            fe -= PUSH * sb
        c, s = math.cos(ul[2]), math.sin(ul[2])
        return (dp[0] + c * fn + s * fe, dp[1] - s * fn + c * fe, dp[2])   # NED -> body frame


DP_PUSH = registry.UNBERTHING_METHODS.register("DP_PUSH", DPPush())
