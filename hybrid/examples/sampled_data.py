"""A sampled-data loop: a scalar plant under a zero-order-hold state feedback.

State (x, u, tau): plant x' = a x + b u, held input u' = 0, timer tau' = 1 on
C = {tau <= T_s}; at tau >= T_s the controller samples: u+ = -k x, tau+ = 0.
Jumps happen at exactly t = k T_s, and at the sample instants

    x_{k+1} = (e^{a T_s} - b k (e^{a T_s} - 1)/a) x_k      (a != 0),

the exact discretisation, which the solution must match.
"""

import math

import numpy as np

from ..sets import Sublevel
from ..system import HybridSystem


def system(a=0.5, b=1.0, k=2.0, Ts=0.1):
    if not Ts > 0:
        raise ValueError(f"Ts must be > 0, got {Ts}")
    return HybridSystem(
        lambda x: np.array([a * x[0] + b * x[1], 0.0, 1.0]),
        lambda x: np.array([x[0], -k * x[0], 0.0]),
        flow_set=Sublevel(lambda x: x[2] - Ts, "tau<=Ts"),
        jump_set=Sublevel(lambda x: Ts - x[2], "tau>=Ts"),
        state_names=("x", "u", "tau"), name="sampled-data loop")


def discrete_gain(a=0.5, b=1.0, k=2.0, Ts=0.1):
    """x_{k+1} / x_k of the exact discretisation with u_k = -k x_k."""
    ead = math.exp(a * Ts)
    gamma = b * (ead - 1) / a if a != 0 else b * Ts
    return ead - gamma * k


def samples(n, x_init=1.0, **params):
    """Plant state at the first n sample instants 0, T_s, ..., (n - 1) T_s (u applied from t = 0)."""
    return x_init * discrete_gain(**params) ** np.arange(n)


# start just at a sample instant so u_0 = -k x_0 is applied from t = 0
x0 = np.array([1.0, -2.0, 0.0])
t_span = (0.0, 2.0)
