"""A geometric Zeno system: a timer whose period halves at every jump.

State (tau, T): tau' = 1, T' = 0 on C = {tau <= T}; jump when tau >= T to
(0, T/2). From (0, 1) the jumps are at t_k = 2 - 2**(1 - k), k = 1, 2, ...,
accumulating at t = 2, where the solver must stop with ZENO instead of hanging.
"""

import numpy as np

from ..sets import Sublevel
from ..system import HybridSystem


def system(ratio=0.5):
    if not 0 < ratio < 1:
        raise ValueError(f"ratio must be in (0, 1), got {ratio}")
    return HybridSystem(
        lambda x: np.array([1.0, 0.0]),
        lambda x: np.array([0.0, ratio * x[1]]),
        flow_set=Sublevel(lambda x: x[0] - x[1], "tau<=T"),
        jump_set=Sublevel(lambda x: x[1] - x[0], "tau>=T"),
        state_names=("tau", "T"), name="geometric Zeno")


def jump_times(k, T0=1.0, ratio=0.5):
    """t_k = T0 (1 - ratio**k) / (1 - ratio); for T0 = 1, ratio = 1/2: 2 - 2**(1 - k)."""
    k = np.asarray(k, dtype=float)
    return T0 * (1 - ratio ** k) / (1 - ratio)


def zeno_time(T0=1.0, ratio=0.5):
    return T0 / (1 - ratio)


x0 = np.array([0.0, 1.0])
t_span = (0.0, 5.0)
