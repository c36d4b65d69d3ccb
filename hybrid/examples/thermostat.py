"""A thermostat with hysteresis.

State (T, q): room temperature T (degC) and heater mode q in {0, 1}.
    T' = -a (T - T_out) + q * h
    C = {q = 0, T >= T_low} ∪ {q = 1, T <= T_high}
    D = {q = 0, T <= T_low} ∪ {q = 1, T >= T_high},   g: q -> 1 - q

The band [T_low, T_high] makes the switching chatter-free: after a switch the
temperature must cross the whole band before the next one. From T_low with the
heater just on, the heating phase lasts

    t_on  = (1/a) ln((T_low - T_inf_on) / (T_high - T_inf_on)),   T_inf_on = T_out + h/a,
and the cooling phase
    t_off = (1/a) ln((T_high - T_out) / (T_low - T_out)).

The mode q is a real state flowing with q' = 0; "q = 0" is the set
{q <= 1/2} and "q = 1" is {q >= 1/2}.
"""

import math

import numpy as np

from ..sets import Sublevel
from ..system import HybridSystem


def system(a=0.1, T_out=10.0, h=2.5, T_low=18.0, T_high=22.0):
    if not T_low < T_high:
        raise ValueError("T_low must be below T_high")
    if not T_out + h / a > T_high:
        raise ValueError("the heater cannot reach T_high: need T_out + h/a > T_high")
    off = Sublevel(lambda x: x[1] - 0.5, "q=0")
    on = Sublevel(lambda x: 0.5 - x[1], "q=1")
    return HybridSystem(
        lambda x: np.array([-a * (x[0] - T_out) + x[1] * h, 0.0]),
        lambda x: np.array([x[0], 1.0 - x[1]]),
        flow_set=(off & Sublevel(lambda x: T_low - x[0], "T>=T_low"))
        | (on & Sublevel(lambda x: x[0] - T_high, "T<=T_high")),
        jump_set=(off & Sublevel(lambda x: x[0] - T_low, "T<=T_low"))
        | (on & Sublevel(lambda x: T_high - x[0], "T>=T_high")),
        state_names=("temperature", "heater"), name="thermostat")


def phase_durations(a=0.1, T_out=10.0, h=2.5, T_low=18.0, T_high=22.0):
    """(t_on, t_off): closed-form durations of the heating and cooling phases."""
    T_inf = T_out + h / a
    t_on = math.log((T_low - T_inf) / (T_high - T_inf)) / a
    t_off = math.log((T_high - T_out) / (T_low - T_out)) / a
    return t_on, t_off


x0 = np.array([18.0, 1.0])
t_span = (0.0, 60.0)
