"""What composition costs: the composite's flow map and guards against hand-written flat ones.

The system: a sampled-data loop, plant x' = A x + B u (2 states, y = x) + zero-order hold
(period 0.1) + static gain u = -K z. The flat versions are what one would write by hand for
the same state (plant, held values, timer); the composite state also carries three jump
counters. Run ``python benchmarks/bench_composite.py``; it prints a table.
"""

from __future__ import annotations

import math
import sys
import time
import timeit
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))    # run from a checkout without installing

import hybrid
from hybrid.composite import connect, linear_system, memoryless, zero_order_hold
from hybrid.sets import Sublevel

A = np.array([[0.0, 1.0], [-2.0, -0.3]])
B = np.array([[0.0], [1.0]])
K = np.array([[1.5, 0.8]])
T = 0.1


def composite():
    plant = linear_system(A, B, np.eye(2), name="plant")
    zoh = zero_order_hold(T, 2, name="zoh")
    gain = memoryless(lambda z: -K @ z, 2, 1, name="gain")
    loop = connect([plant, zoh, gain], {"zoh.u": "plant.y", "gain.u": "zoh.y", "plant.u": "gain.y"})
    return loop, loop.initial_state(plant=[1.0, -0.5], zoh=[0.0, 0.0, T])


def flat():
    tail = np.array([0.0, 0.0, 1.0])

    def f(x, t, j):
        return np.concatenate((A @ x[:2] + B @ (-K @ x[2:4]), tail))

    def g(x, t, j):
        return np.array([x[0], x[1], x[0], x[1], x[4] - T])

    H = hybrid.HybridSystem(f, g, Sublevel(lambda x, t, j: x[4] - T), Sublevel(lambda x, t, j: T - x[4]),
                            state_names=("x0", "x1", "z0", "z1", "tau"))
    return H, np.array([1.0, -0.5, 0.0, 0.0, T])


def best(stmt, number, repeat):
    """Least CPU time (process_time: robust to other load on the machine) over ``repeat`` runs."""
    return min(timeit.repeat(stmt, number=number, repeat=repeat, timer=time.process_time))


def paired(stmt_a, stmt_b, number, repeat):
    """Best times of two statements measured alternately, so drifting load hits both alike."""
    ta, tb = math.inf, math.inf
    for _ in range(repeat):
        ta = min(ta, best(stmt_a, number, 1))
        tb = min(tb, best(stmt_b, number, 1))
    return ta, tb


def main():
    Hc, xc = composite()
    Hf, xf = flat()
    np.testing.assert_allclose(Hc.flow(xc)[:5], Hf.flow(xf))
    rows = []
    for label, c, f in [
        ("flow map", (Hc._f, xc, 0.0, 0), (Hf._f, xf, 0.0, 0)),
        ("C guard", (Hc.flow_set.guard(), xc, 0.0, 0), (Hf.flow_set.guard(), xf, 0.0, 0)),
        ("D guard", (Hc.jump_set.guard(), xc, 0.0, 0), (Hf.jump_set.guard(), xf, 0.0, 0)),
        ("jump map", (Hc._g, xc, 0.0, 0), (Hf._g, xf, 0.0, 0)),
    ]:
        fc, *ac = c
        ff, *af = f
        n = 5000
        tc, tf = paired(lambda: fc(*ac), lambda: ff(*af), n, 15)
        tc, tf = tc / n, tf / n
        rows.append((label, tc * 1e6, tf * 1e6, tc / tf))
    for rtol in (1e-6, 1e-10):
        kw = dict(rtol=rtol, atol=rtol * 1e-3)
        tc, tf = paired(lambda: hybrid.solve(Hc, xc, (0.0, 10.0), **kw),
                        lambda: hybrid.solve(Hf, xf, (0.0, 10.0), **kw), 1, 7)
        sc, sf = hybrid.solve(Hc, xc, (0.0, 10.0), **kw), hybrid.solve(Hf, xf, (0.0, 10.0), **kw)
        assert sc.jump_count == sf.jump_count
        rows.append((f"solve 10 s, rtol={rtol:g} (ms)", tc * 1e3, tf * 1e3, tc / tf))
        rows.append(("  steps / flow-map calls", f"{sc.nsteps}/{sc.nfev}", f"{sf.nsteps}/{sf.nfev}", None))
        tc = tc / sc.nfev
        tf = tf / sf.nfev
        rows.append(("  solve time per flow-map call (us)", tc * 1e6, tf * 1e6, tc / tf))

    w = max(len(r[0]) for r in rows)
    print(f"{'':{w}}  {'composite':>10}  {'flat':>10}  {'ratio':>6}")
    print(f"{'(per call, us)':{w}}")
    for label, c, f, r in rows:
        if r is None:
            print(f"{label:{w}}  {c:>10}  {f:>10}")
        else:
            print(f"{label:{w}}  {c:10.3f}  {f:10.3f}  {r:6.2f}")
    print("\ngenerated flow map and guards:\n")
    print(Hc.source)


if __name__ == "__main__":
    main()
