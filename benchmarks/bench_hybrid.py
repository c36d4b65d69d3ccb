"""Bouncing ball, restitution 0.99, 1,000 jumps: hybrid.solve against a plain solve_ivp loop.

Prints a table: wall time per jump, largest relative jump-time error against the closed
form, and our overhead as a ratio to the baseline measured in the same run.

    python benchmarks/bench_hybrid.py [--jumps 1000] [--repeat 5]
"""

import argparse
import time

import numpy as np
from scipy.integrate import solve_ivp

import hybrid
from hybrid.examples import bouncing_ball

G, LAM, H0 = 9.81, 0.99, 1.0
RTOL, ATOL = 1e-10, 1e-12


def baseline(n_jumps):
    """What a user writes without this library: solve_ivp with a terminal event, restarted by hand."""
    def f(t, x):
        return [x[1], -G]

    def ground(t, x):
        return x[0]
    ground.terminal, ground.direction = True, -1

    t, x = 0.0, np.array([H0, 0.0])
    times = []
    while len(times) < n_jumps:
        r = solve_ivp(f, (t, 1e3), x, events=ground, rtol=RTOL, atol=ATOL)
        t = float(r.t_events[0][0])
        xe = r.y_events[0][0]
        x = np.array([0.0, -LAM * xe[1]])
        times.append(t)
    return np.array(times)


def ours(n_jumps):
    sol = hybrid.solve(bouncing_ball.system(G, LAM), [H0, 0.0], (0.0, 1e3), n_jumps, rtol=RTOL, atol=ATOL)
    assert sol.jump_count == n_jumps, sol.message
    return np.asarray(sol.jump_times)


def ours_no_scan(n_jumps):
    sol = hybrid.solve(bouncing_ball.system(G, LAM), [H0, 0.0], (0.0, 1e3), n_jumps, rtol=RTOL, atol=ATOL,
                       event_scan=0, dense_output=False)
    return np.asarray(sol.jump_times)


def measure(fn, n, repeat):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        times = fn(n)
        best = min(best, time.perf_counter() - t0)
    exact = bouncing_ball.jump_times(np.arange(1, n + 1), H0, G, LAM)
    return best, float(np.max(np.abs(times - exact) / exact))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jumps", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    rows = [("plain solve_ivp loop (baseline)", baseline),
            ("hybrid.solve (defaults: event_scan=4, dense)", ours),
            ("hybrid.solve (event_scan=0, no dense)", ours_no_scan)]
    results = [(name,) + measure(fn, a.jumps, a.repeat) for name, fn in rows]
    base = results[0][1]
    print(f"bouncing ball, restitution {LAM}, {a.jumps} jumps, rtol {RTOL:g}, best of {a.repeat}")
    print(f"{'solver':48s} {'wall s':>8s} {'ms/jump':>8s} {'max rel err':>12s} {'ratio':>6s}")
    for name, wall, err in results:
        print(f"{name:48s} {wall:8.3f} {1e3 * wall / a.jumps:8.3f} {err:12.2e} {wall / base:6.2f}")
    print("targets: < 0.2 ms/jump, error < 1e-10, ratio < 1.3")


if __name__ == "__main__":
    main()
