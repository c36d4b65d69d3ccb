"""Bouncing ball: height h, velocity v, gravity gamma, restitution lam.

    C = {h >= 0},  f = (v, -gamma)
    D = {h <= 0, v <= 0},  g = (0, -lam v)

From rest at height h0 the first impact is at t_1 = sqrt(2 h0 / gamma) and each
bounce k >= 1 lasts 2 lam**k t_1, so

    t_k = t_1 (1 + 2 lam (1 - lam**(k-1)) / (1 - lam)),

and the jumps accumulate at the Zeno time t_1 (1 + lam) / (1 - lam).
"""

import math

import numpy as np

from ..sets import Sublevel
from ..system import HybridSystem

#: gravity, m/s^2 (standard gravity)
GAMMA = 9.81


def system(gamma=GAMMA, lam=0.8):
    """The bouncing ball as a HybridSystem with states (height, velocity)."""
    if not gamma > 0:
        raise ValueError(f"gamma must be > 0, got {gamma}")
    if not 0 <= lam < 1:
        raise ValueError(f"lam must be in [0, 1), got {lam}")

    def f(x):
        return np.array([x[1], -gamma])

    def g(x):
        return np.array([0.0, -lam * x[1]])

    return HybridSystem(f, g,
                        flow_set=Sublevel(lambda x: -x[0], "h>=0"),
                        jump_set=Sublevel(lambda x: x[0], "h<=0") & Sublevel(lambda x: x[1], "v<=0"),
                        state_names=("height", "velocity"), name="bouncing ball")


def jump_times(k, h0=1.0, gamma=GAMMA, lam=0.8):
    """Closed-form time of the k-th impact (k = 1, 2, ...) from rest at h0."""
    k = np.asarray(k, dtype=float)
    t1 = math.sqrt(2 * h0 / gamma)
    return t1 * (1 + 2 * lam * (1 - lam ** (k - 1)) / (1 - lam))


def zeno_time(h0=1.0, gamma=GAMMA, lam=0.8):
    """Time at which the impacts accumulate: sqrt(2 h0/gamma) (1 + lam)/(1 - lam)."""
    return math.sqrt(2 * h0 / gamma) * (1 + lam) / (1 - lam)


x0 = np.array([1.0, 0.0])
t_span = (0.0, 10.0)


def main(argv=None):
    """``python -m hybrid.examples [--plot FILE.png]``: solve the ball, print its jump times, plot it."""
    import argparse

    from ..solver import solve
    ap = argparse.ArgumentParser(prog="python -m hybrid.examples", description="Solve the bouncing ball, print "
                                 "its jump times against the closed form, and plot it.")
    ap.add_argument("--plot", default="bouncing_ball.png", help="PNG to write (default bouncing_ball.png)")
    ap.add_argument("--lam", type=float, default=0.8, help="restitution (default 0.8)")
    a = ap.parse_args(argv)
    sol = solve(system(lam=a.lam), x0, t_span, rtol=1e-10, atol=1e-12)
    k = np.arange(1, sol.jump_count + 1)
    exact = jump_times(k, lam=a.lam)
    print(f"{sol.jump_count} impacts, termination {sol.termination}; Zeno time {zeno_time(lam=a.lam):.12f} s")
    print(" k   t_k (solver)        t_k (closed form)   rel. error")
    for i in range(min(10, sol.jump_count)):
        print(f"{i + 1:2d}   {sol.jump_times[i]:.15f}   {exact[i]:.15f}   {abs(sol.jump_times[i] - exact[i]) / exact[i]:.1e}")
    from matplotlib.figure import Figure

    from ..plotting import plot_flows, plot_time_domain
    fig = Figure(figsize=(8, 6), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1)
    plot_flows(sol, ax=ax1)
    plot_time_domain(sol, ax=ax2)
    ax1.set_title(f"bouncing ball, restitution {a.lam}")
    fig.savefig(a.plot, dpi=110)
    print(f"figure: {a.plot}")

