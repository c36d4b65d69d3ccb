"""A periodic timer's equal flows followed by one instantaneous pair of jumps is not Zeno.

The docking loop with ``control.observer = true`` samples its sensor every T_s (a timer jump), so
between contact events every flow has the same length; a contact arrival that releases another
wall at the same instant is a pair of jumps with a zero-length flow between them. The Zeno rule
counted the equal flows as a non-increasing run and declared an accumulation at the pair
(s2_unb2_sw1_ff with the observer ended ZENO at t = 205.1 s).
"""

import numpy as np

import hybrid
from hybrid import HybridSystem, TerminationCause as TC, solve
from hybrid.sets import Sublevel

T, T_EV = 0.1, 1.25      # the timer's period; the event (a two-stage jump) between two samples


def _gd(x):
    tau, c, m = x
    return min(T - tau, (T_EV - c) if m == 0 else np.inf, -1.0 if m == 1 else np.inf)


def _g(x):
    tau, c, m = x
    if m == 1:
        return np.array([tau, c, 2.0])         # the second jump of the pair, at the same instant
    if m == 0 and c >= T_EV - 1e-9:
        return np.array([tau, c, 1.0])
    return np.array([0.0, c, m])               # a sample


def test_timer_then_simultaneous_pair_is_not_zeno():
    H = HybridSystem(lambda x: np.array([1.0, 1.0, 0.0]), _g, jump_set=Sublevel(_gd))
    sol = solve(H, [0.0, 0.0, 0.0], (0.0, 3.0))
    assert sol.termination is TC.T_END, sol.message
    assert sol.x_final[2] == 2.0 and sol.jump_count >= 29 + 2      # every sample and the pair


def test_ensemble_timer_then_simultaneous_pair_is_not_zeno():
    def gd(X, t, j, p):
        m = X[:, 2]
        return np.minimum(T - X[:, 0], np.where(m == 0, T_EV - X[:, 1], np.where(m == 1, -1.0, np.inf)))

    def g(X, t, j, p):
        return np.array([_g(x) for x in X])

    V = hybrid.VectorizedSystem(lambda X, t, j, p: np.tile([1.0, 1.0, 0.0], (len(X), 1)), g, jump_guard=gd)
    (sol,) = hybrid.solve_ensemble(V, np.zeros((1, 3)), (0.0, 3.0))
    assert sol.termination is TC.T_END, sol.message
    assert sol.x_final[2] == 2.0 and sol.jump_count >= 29 + 2      # every sample and the pair
