"""Bouncing ball, restitution 0.99, 1,000 jumps: hybrid.solve against a plain solve_ivp loop.

Prints a table: wall time per jump, largest relative jump-time error against the closed
form, and our overhead as a ratio to the baseline measured in the same run (the runs are
interleaved and the best of ``--repeat`` kept, so a busy machine moves both alike). Then
two cases of issue 8: a long-horizon sampled-data loop (1 kHz on t_span=(0, 1e9), which
used to end ZENO at t = 0.05) and grazing contacts (a tangential touch and a thin jump set
crossed inside one step, which step-end checks miss). Last, the solver's own cost per step
(CPU, beside a bare scipy RK45 loop, on a 48-dimensional linear flow).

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


def measure_all(fns, n, repeat):
    """Best wall time of each function, interleaved over ``repeat`` rounds, and its max rel. error."""
    best = [np.inf] * len(fns)
    times = [None] * len(fns)
    for _ in range(repeat):
        for k, fn in enumerate(fns):
            t0 = time.perf_counter()
            times[k] = fn(n)
            best[k] = min(best[k], time.perf_counter() - t0)
    exact = bouncing_ball.jump_times(np.arange(1, n + 1), H0, G, LAM)
    return [(b, float(np.max(np.abs(tk - exact) / exact))) for b, tk in zip(best, times)]


def sampled_data_case(n_jumps=5000, event_locate="illinois"):
    """x' = u, u <- -x every 1 ms, on t_span=(0, 1e9) with max_step=1e-3 (the horizon must not matter)."""
    T = 1e-3
    H = hybrid.HybridSystem(lambda x: np.array([x[1], 0.0, 1.0]), lambda x: np.array([x[0], -x[0], 0.0]),
                            flow_set=hybrid.Sublevel(lambda x: x[2] - T), jump_set=hybrid.Sublevel(lambda x: T - x[2]))
    t0 = time.perf_counter()
    sol = hybrid.solve(H, [1.0, -1.0, 0.0], (0.0, 1e9), n_jumps, max_step=T, event_locate=event_locate)
    wall = time.perf_counter() - t0
    err = float(np.max(np.abs(sol.jump_times - T * np.arange(1, sol.jump_count + 1))))
    return sol, wall, err


def grazing_cases():
    """(name, jumps found with defaults, with event_scan=0, expected, wall s) for the grazing systems."""
    tangent = hybrid.HybridSystem(lambda x: np.array([2 - 2 * x[1], 1.0]), lambda x: np.array([x[0], x[1] + 10]),
                                  jump_set=hybrid.Superlevel(lambda x: x[0] - 1))
    thin = hybrid.HybridSystem(lambda x: np.array([1.0, 0.0]), lambda x: np.array([x[0], 1.0]),
                               jump_set=hybrid.Superlevel(lambda x: x[0] - 1) & hybrid.Sublevel(lambda x: x[0] - 1.01)
                               & hybrid.Sublevel(lambda x: x[1] - 0.5))
    out = []
    for name, H, x0, span in (("x = 2t - t^2 touches D = {x >= 1}", tangent, [0.0, 0.0], (0.0, 3.0)),
                              ("x' = 1 through D = {1 <= x <= 1.01}", thin, [0.0, 0.0], (0.0, 50.0))):
        t0 = time.perf_counter()
        sol = hybrid.solve(H, x0, span)
        wall = time.perf_counter() - t0
        blind = hybrid.solve(H, x0, span, event_scan=0)
        out.append((name, sol.jump_count, blind.jump_count, 1, wall, float(sol.jump_times[0]) if sol.jump_count else None))
    return out


def step_overhead_case(repeat, n=48, t_end=200.0):
    """CPU us per step of a bare scipy RK45 loop and of hybrid.solve (no guard; a constant guard that is
    sampled at every scan point) on x' = A x in n dimensions, max_step=0.1 (2001 steps): the solver's own
    per-step cost is the difference."""
    from scipy.integrate import RK45
    A = -np.eye(n) + 0.1 * np.random.default_rng(0).standard_normal((n, n))
    x0 = np.ones(n)
    free = hybrid.HybridSystem(lambda x: A @ x, lambda x: x)
    guarded = hybrid.HybridSystem(lambda x: A @ x, lambda x: x, flow_set=hybrid.Sublevel(lambda x: -1.0),
                                  jump_set=hybrid.Sublevel(lambda x: 1.0))

    def bare():
        s = RK45(lambda t, y: A @ y, 0.0, x0, t_end, rtol=1e-6, atol=1e-9, max_step=0.1)
        k = 0
        while s.status == "running":
            s.step()
            k += 1
        return k

    def solve(H):
        # no dense output kept, as the bare loop keeps none (the guarded run still builds it to scan)
        return lambda: hybrid.solve(H, x0, (0.0, t_end), rtol=1e-6, atol=1e-9, max_step=0.1,
                                    dense_output=False).nsteps

    rows = [("bare scipy RK45 loop", bare), ("hybrid.solve, no guard", solve(free)),
            ("hybrid.solve, constant guard", solve(guarded))]
    best = [np.inf] * len(rows)
    for _ in range(repeat):
        for k, (_, fn) in enumerate(rows):
            t0 = time.process_time()
            steps = fn()
            best[k] = min(best[k], (time.process_time() - t0) / steps)
    return [(name, 1e6 * b, 1e6 * (b - best[0])) for (name, _), b in zip(rows, best)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jumps", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    rows = [("plain solve_ivp loop (baseline)", baseline),
            ("hybrid.solve (defaults: event_scan=4, dense)", ours),
            ("hybrid.solve (event_scan=0, no dense)", ours_no_scan)]
    results = [(name,) + r for (name, _), r in zip(rows, measure_all([fn for _, fn in rows], a.jumps, a.repeat))]
    base = results[0][1]
    print(f"bouncing ball, restitution {LAM}, {a.jumps} jumps, rtol {RTOL:g}, best of {a.repeat}")
    print(f"{'solver':48s} {'wall s':>8s} {'ms/jump':>8s} {'max rel err':>12s} {'ratio':>6s}")
    for name, wall, err in results:
        print(f"{name:48s} {wall:8.3f} {1e3 * wall / a.jumps:8.3f} {err:12.2e} {wall / base:6.2f}")
    print("targets: error < 1e-10, ratio <= 0.7 (issue 8)")
    print()
    base_ms = None
    for loc in ("illinois", "dekker"):
        best = None
        for _ in range(a.repeat):
            sol, wall, err = sampled_data_case(event_locate=loc)
            best = wall if best is None else min(best, wall)
        ms = 1e3 * best / max(1, sol.jump_count)
        base_ms = base_ms or ms
        print(f"sampled data, 1 kHz, t_span=(0, 1e9), max_step=1e-3, event_locate={loc!r}: {sol.jump_count} jumps, "
              f"termination {sol.termination}, t_final {sol.t_final:.6g}, max |t_k - k T| {err:.2e}, "
              f"{ms:.3f} ms/jump ({base_ms / ms:.2f}x the default)")
    print("\ngrazing (default settings)                jumps  event_scan=0  expected  wall s   t_jump")
    for name, found, blind, exp, wall, tj in grazing_cases():
        print(f"{name:40s} {found:6d} {blind:13d} {exp:9d} {wall:7.4f}   {tj}")
    print(f"\nper-step cost, x' = A x, n = 48, max_step 0.1, CPU best of {a.repeat}   us/step  over bare")
    for name, us, over in step_overhead_case(a.repeat):
        print(f"{name:52s} {us:8.1f} {over:10.1f}")


if __name__ == "__main__":
    main()
