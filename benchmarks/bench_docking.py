"""Closed-loop speed: every thesis case, the gusting-wind UNB2 case, and the plant alone in open water.

Prints tables: simulated time, wall time, real-time factor, solver steps and flow-map
evaluations per case; µs per closed-loop flow-map evaluation; and, as a baseline measured
in the same run, the same closed-loop flow map integrated by fixed-step explicit Euler
(dt = 0.01 s, no events: what a hand-written simulator loop costs, the style of Fossen's
PythonVehicleSimulator).

Then the solver's floor at the thesis case's counts: the same span, tolerances, number of
jumps and about as many steps on maps that cost next to nothing (what no model, however fast,
removes), beside the case in the same run.

    python benchmarks/bench_docking.py [--quick] [--seeds K]
    python benchmarks/bench_docking.py --against TREE [--pairs K]

``--against TREE`` times only the thesis case, in fresh processes, alternating this checkout with the
checkout TREE of another commit (``git worktree add /tmp/old <commit>``), and prints both and their
ratio: the baseline of a change measured in the same run (issue 12's seventh session compared the
code at the issue's filing, e87b0c2, this way).

Python's hash seed moves a solve's instruction count by about 0.7 % (docs/envelopes.md, Cost), so
one process's timing of the thesis case carries that spread: ``--seeds K`` also times it in K fresh
processes with ``PYTHONHASHSEED`` = 0 .. K-1 (CPU time, best of the repeats in each) and prints
each and their range. The header names the seed of this process.
"""

import argparse
import os
import subprocess
import sys
import time
import timeit

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from docking import closed_loop, scenario  # noqa: E402


def timed_solve(cfg, repeat=3):
    loop = closed_loop.build(cfg)
    best, sol = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        sol = loop.solve()
        best = min(best, time.perf_counter() - t0)
    return loop, sol, best


def flow_us(loop, t=200.0):
    x = loop.x0.copy()
    x[loop.index("plant.t")] = t
    f = loop.system._f
    n = 3000
    return min(timeit.repeat(lambda: f(x, t, 0), number=n, repeat=5)) / n * 1e6


def euler_baseline(loop, t_end, dt=0.01):
    f = loop.system._f
    x = loop.x0.copy()
    t0 = time.perf_counter()
    t = 0.0
    for _ in range(int(round(t_end / dt))):
        x = x + dt * f(x, t, 0)
        t += dt
    return time.perf_counter() - t0


#: The thesis case of the issue's single-run target (issue 12: one 400 s case in <= 50 ms).
THESIS_CASE = "s2_unb2_sw1_ff"


def best_cpu(fn, repeat):
    """``(best CPU time of fn() over repeat calls (s), the last call's result)``."""
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t0)
    return best, out


def cpu_best(name=THESIS_CASE, repeat=5):
    """CPU time (s) of one solve of scenario ``name``, best of ``repeat`` (after one warm-up solve)."""
    loop = closed_loop.build(scenario.load(name))
    loop.solve()
    return best_cpu(loop.solve, repeat)[0]


def solver_floor(name=THESIS_CASE, repeat=5):
    """The solver's own cost at the thesis case's counts: CPU ms of the case, and of a system whose
    maps cost next to nothing (a linear flow with as many states as the case, and a jump set
    ``x_0 >= T`` with ``x_0' = 1``, reset at each jump) integrated over the same span with the
    same tolerances, the same number of jumps and about as many steps (``max_step`` the case's
    mean step). The difference is what the docking models cost; the floor is what no model,
    however fast, removes (scipy's RK45 step, the event scan, location and the jump bookkeeping).
    Returns ``(case ms, floor ms, case (steps, jumps), floor (steps, jumps), states, us per flow
    map call, us per guard call)`` (the last two the floor system's, measured)."""
    import hybrid
    cfg = scenario.load(name)
    loop = closed_loop.build(cfg)
    sol = loop.solve()                      # the warm-up solve of the case's timing too
    case = best_cpu(loop.solve, repeat)[0]
    sim, T = cfg["sim"], float(sol.t_final)
    n = len(loop.state_names)
    A = -0.05 * np.eye(n) + 0.2 * (np.eye(n, k=1) - np.eye(n, k=-1))
    A[0, :] = 0.0
    b = np.zeros(n)
    b[0] = 1.0
    period = T / max(sol.jump_count, 1)

    def reset(x):
        y = x.copy()
        y[0] = 0.0
        return y
    H = hybrid.HybridSystem(lambda x: A.dot(x) + b, reset, jump_set=hybrid.Sublevel(lambda x: period - x[0]))
    x0 = np.ones(n)
    x0[0] = 0.0
    f, g = H._f, H.jump_set.guard()
    us_f = min(timeit.repeat(lambda: f(x0, 0.0, 0), number=5000, repeat=5)) / 5000 * 1e6
    us_g = min(timeit.repeat(lambda: g(x0, 0.0, 0), number=5000, repeat=5)) / 5000 * 1e6
    kw = dict(rtol=sim["rtol"], atol=sim["atol"], max_step=min(float(sim["max_step"]), T / sol.nsteps))
    best, fs = best_cpu(lambda: hybrid.solve(H, x0, (0.0, T), 10 * sol.jump_count + 10, **kw), repeat)
    return case * 1e3, best * 1e3, (sol.nsteps, sol.jump_count), (fs.nsteps, fs.jump_count), n, us_f, us_g


def hash_seed_spread(k, name=THESIS_CASE, repeat=5):
    """:func:`cpu_best` of ``name`` in ``k`` fresh processes, ``PYTHONHASHSEED`` = 0 .. k-1 (ms each)."""
    out = []
    for seed in range(k):
        env = dict(os.environ, PYTHONHASHSEED=str(seed))
        r = subprocess.run([sys.executable, os.path.abspath(__file__), "--one", name, "--repeat", str(repeat)],
                           env=env, capture_output=True, text=True, check=True)
        out.append(float(r.stdout.split()[-1]))
    return out


#: The timing a child process runs in a checkout of another commit (``--against``): only names every
#: version has had (``scenario.load``, ``closed_loop.build``, ``loop.solve``), so an old tree runs it.
_CHILD = """
import sys, time
from docking import closed_loop, scenario
loop = closed_loop.build(scenario.load(sys.argv[1]))
loop.solve()
best = float("inf")
for _ in range(int(sys.argv[2])):
    t0 = time.process_time()
    loop.solve()
    best = min(best, time.process_time() - t0)
print(best * 1e3)
"""


def against(tree, pairs, name=THESIS_CASE, repeat=7):
    """CPU ms (best of ``repeat``) of ``name`` in fresh processes, alternating this checkout and the
    checkout ``tree`` (another commit, e.g. ``git worktree add /tmp/old <commit>``) ``pairs`` times:
    ``(this tree's ms list, tree's ms list)``, a baseline measured in the same run."""
    here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    out = ([], [])
    for _ in range(pairs):
        for k, root in enumerate((here, tree)):
            env = dict(os.environ, PYTHONPATH=os.path.abspath(root))
            r = subprocess.run([sys.executable, "-c", _CHILD, name, str(repeat)], cwd=root, env=env,
                               capture_output=True, text=True)
            if r.returncode != 0:
                raise SystemExit(f"bench_docking: --against {tree}: the child failed: "
                                 f"{(r.stderr.strip().splitlines() or ['?'])[-1]}")
            out[k].append(float(r.stdout.split()[-1]))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one repeat, fewer cases")
    ap.add_argument("--seeds", type=int, default=0, metavar="K",
                    help=f"also time {THESIS_CASE} in K processes with PYTHONHASHSEED 0..K-1")
    ap.add_argument("--against", metavar="TREE",
                    help=f"only time {THESIS_CASE} here and in the checkout TREE (another commit), alternated")
    ap.add_argument("--pairs", type=int, default=3, metavar="K", help="alternated pairs for --against (3)")
    ap.add_argument("--one", metavar="NAME", help=argparse.SUPPRESS)      # a --seeds child: print CPU ms
    ap.add_argument("--repeat", type=int, default=5, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.one:
        print(f"{cpu_best(a.one, a.repeat) * 1e3:.3f}")
        return
    if a.seeds < 0:
        raise SystemExit(f"bench_docking: --seeds must be >= 0, got {a.seeds}")
    if a.against is not None:
        if not os.path.isdir(os.path.join(a.against, "docking")):
            raise SystemExit(f"bench_docking: --against must be a checkout holding docking/, got {a.against!r}")
        if a.pairs < 1:
            raise SystemExit(f"bench_docking: --pairs must be >= 1, got {a.pairs}")
        mine, theirs = against(a.against, a.pairs)
        print(f"{THESIS_CASE}, CPU ms (best of 7, fresh processes, {a.pairs} alternated pairs)")
        print(f"  this checkout : {min(mine):7.1f} - {max(mine):7.1f}  ({', '.join(f'{v:.1f}' for v in mine)})")
        print(f"  {a.against:14s}: {min(theirs):7.1f} - {max(theirs):7.1f}  "
              f"({', '.join(f'{v:.1f}' for v in theirs)})")
        print(f"  ratio (best / best): {min(mine) / min(theirs):.3f}  (< 1: this checkout is faster)")
        return
    rep = 1 if a.quick else 3
    print(f"PYTHONHASHSEED of this process: {os.environ.get('PYTHONHASHSEED', 'random')}")
    names = [n for n, _ in scenario.list_scenarios()]
    if a.quick:
        names = names[:3]
    print(f"{'case':28s} {'sim s':>6s} {'wall s':>7s} {'x real':>7s} {'steps':>6s} {'nfev':>6s} {'jumps':>6s}")
    rows = []
    for name in names:
        cfg = scenario.load(name)
        loop, sol, wall = timed_solve(cfg, rep)
        rows.append(sol.t_final / wall)
        print(f"{name:28s} {sol.t_final:6.0f} {wall:7.3f} {sol.t_final / wall:7.0f} {sol.nsteps:6d} {sol.nfev:6d} "
              f"{sol.jump_count:6d}")
    print()
    cfg = scenario.load("s2_unb2_sw1_ff", {"wind.spectrum": "norsok", "sim.t_end": 500.0})
    loop, sol, wall = timed_solve(cfg, rep)
    us = flow_us(loop)
    base = euler_baseline(loop, 500.0)
    print("gusting-wind UNB2 (s2_unb2_sw1_ff, NORSOK gusts, 500 s)")
    print(f"  hybrid.solve RK45 + events : {wall:7.3f} s wall, {500.0 / wall:7.0f} x real time, "
          f"{sol.nsteps} steps, {sol.nfev} flow evaluations, {sol.jump_count} jumps ({sol.termination})")
    print(f"  fixed-step Euler, dt 0.01 s: {base:7.3f} s wall, {500.0 / base:7.0f} x real time (no events, "
          f"no error control; baseline)")
    print(f"  ratio hybrid/Euler wall    : {wall / base:7.2f}")
    print(f"  closed-loop flow map       : {us:7.1f} us per evaluation")
    print("targets: gusting UNB2 >= 2000 x real time (500 s in < 0.25 s), flow map < 20 us")
    print()
    # the plant alone in open water under gusts (issue 3): vessel + thrusters + quay + NORSOK wind
    import hybrid
    from hybrid.sets import Sublevel
    cfg = scenario.load("s2_unb2_sw1", {"wind.spectrum": "norsok", "wind.onset": 0.0, "sim.t_end": 500.0})
    plant = closed_loop.build(cfg).plant
    zero = np.zeros(3)
    H = hybrid.HybridSystem(lambda x: plant.flow(x, zero), lambda x: plant.jump(x, zero),
                            jump_set=Sublevel(plant.contact_guard))
    x0 = plant.initial_state((0.0, 0.0, 0.0))
    best = np.inf
    for _ in range(rep):
        t0 = time.perf_counter()
        sol = hybrid.solve(H, x0, (0.0, 500.0), rtol=1e-5, atol=1e-7, max_step=2.0)
        best = min(best, time.perf_counter() - t0)
    xs = x0.copy(); xs[9] = 100.0
    us_plant = min(timeit.repeat(lambda: plant.flow(xs, zero), number=3000, repeat=5)) / 3000 * 1e6
    print("open-water plant, gusting wind (NORSOK, U10 2.7 m/s from 180 deg), 500 s")
    print(f"  {best:7.3f} s wall, {500.0 / best:7.0f} x real time, {sol.nsteps} steps; "
          f"plant flow map {us_plant:.1f} us per evaluation (target < 10 us)")
    print(f"median real-time factor over the thesis cases: {np.median(rows):.0f} x")
    print()
    ref = accuracy(rep)
    print()
    solver_levers(rep, ref=ref)
    case, floor, (cs, cj), (fs, fj), n, us_f, us_g = solver_floor()
    print()
    print(f"the solver's floor at {THESIS_CASE}'s counts (CPU best of 5): the case {case:.1f} ms ({cs} steps, "
          f"{cj} jumps); the same span, tolerances and counts on a {n}-state system whose flow map takes "
          f"{us_f:.2f} us and guard {us_g:.2f} us {floor:.1f} ms ({fs} steps, {fj} jumps): "
          f"{100 * floor / case:.0f} % of the case, {case - floor:.1f} ms for the docking models "
          "(the 50 ms target leaves them 50 ms less the floor)")
    if a.seeds:
        ms = hash_seed_spread(a.seeds)
        print()
        print(f"{THESIS_CASE}, CPU ms (best of 5) in {a.seeds} processes, PYTHONHASHSEED 0..{a.seeds - 1}: "
              + ", ".join(f"{v:.1f}" for v in ms)
              + f"; range {min(ms):.1f}-{max(ms):.1f} ({100 * (max(ms) / min(ms) - 1):.1f} %), target <= 50 ms")


#: metrics compared with the tight-tolerance reference (switch times and the judged values)
ACCURACY_KEYS = ("berthing_time", "first_contact_time", "unberthing_start", "clear_time", "handover_time",
                 "impact_speed", "max_bounce", "final_pose_error")


SWITCH_KEYS = ACCURACY_KEYS[:5]


def _deviations(m, mr):
    out = {}
    for k in ACCURACY_KEYS:
        a, b = m.get(k), mr.get(k)
        if a is not None and b is not None:
            out[k] = (abs(a - b) / max(abs(b), 1e-12), abs(a - b))
    return out


def solver_levers(rep=3, name="s2_unb2_sw1_ff", ref=None):
    """Solver settings weighed for the 50 ms target (issue 12): CPU time against the scenario's
    default in the same run, and the deviation from an rtol 1e-10 reference (``ref``: the
    ``(loop, reference metrics)`` :func:`accuracy` returns for ``name``, else solved here)."""
    from docking import metrics
    cfg = scenario.load(name)
    if ref is None:
        loop = closed_loop.build(cfg)
        mr = metrics.compute(loop, loop.solve(rtol=1e-10, atol=1e-12))
    else:
        loop, mr = ref
    names = loop.state_names
    thrust = [names.index(f"plant.tau_{c}") for c in "XYN"]
    atol_thrust = np.full(len(names), float(cfg["sim"]["atol"]))
    atol_thrust[thrust] = 1e-5
    rows = [("default (RK45, event_scan 4)", {}),
            ("event_scan 0 (no interior scan)", {"event_scan": 0}),
            ("RK23", {"method": "RK23"}),
            ("DOP853", {"method": "DOP853"}),
            ("thrust states atol 1e-5 N", {"atol": atol_thrust}),
            # what the 1e-6 accuracy target costs: the impact speed (0.021 m/s at 1:30) is limited by
            # the velocity states' absolute tolerance, so rtol alone does not get there
            ("rtol 1e-7, atol 1e-9", {"rtol": 1e-7, "atol": 1e-9}),
            ("rtol 1e-8, atol 1e-10", {"rtol": 1e-8, "atol": 1e-10})]
    print(f"solver settings weighed ({name}, CPU time best of {rep}; deviations from rtol 1e-10)")
    print(f"  {'setting':34s} {'CPU ms':>7s} {'x default':>9s} {'steps':>6s} {'nfev':>6s} {'switch dev':>10s} "
          f"{'worst dev':>10s}  worst metric")
    base = None
    for label, kw in rows:
        best, sol = best_cpu(lambda: loop.solve(**kw), rep)
        base = base or best
        d = _deviations(metrics.compute(loop, sol), mr)
        sw = max(d[k][0] for k in SWITCH_KEYS if k in d)
        wk = max(d, key=lambda k: d[k][0])
        print(f"  {label:34s} {best * 1e3:7.1f} {base / best:8.2f}x {sol.nsteps:6d} {sol.nfev:6d} {sw:10.1e} "
              f"{d[wk][0]:10.1e}  {wk}")
    print("  (x default > 1 is faster; event_scan 0 gives up the double-crossing and grazing scan, so it is "
          "not the default)")


def accuracy(rep=3, name="s2_unb2_sw1_ff"):
    """One 400 s thesis case at the scenario's tolerance vs a tight-tolerance reference (issue 12).
    Returns ``(loop, reference metrics)`` for :func:`solver_levers`."""
    from docking import metrics
    cfg = scenario.load(name)
    loop, sol, wall = timed_solve(cfg, rep)
    t0 = time.perf_counter()
    ref = loop.solve(rtol=1e-10, atol=1e-12)
    wall_ref = time.perf_counter() - t0
    m = metrics.compute(loop, sol)
    mr = metrics.compute(loop, ref)
    T = sol.t_final
    print(f"one thesis case ({name}, {T:.0f} s): {wall * 1e3:.0f} ms wall, {T / wall:.0f} x real time "
          f"(target <= 50 ms, >= 8,000 x); reference rtol 1e-10/atol 1e-12: {wall_ref:.2f} s "
          f"({wall_ref / wall:.0f} x the default solve)")
    print(f"  {'metric':22s} {'default':>14s} {'reference':>14s} {'rel. dev.':>10s} {'abs. dev.':>10s}")
    d = _deviations(m, mr)
    for k in ACCURACY_KEYS:
        a, b = m.get(k), mr.get(k)
        if k not in d:
            print(f"  {k:22s} {str(a):>14s} {str(b):>14s}")
            continue
        print(f"  {k:22s} {a:14.8g} {b:14.8g} {d[k][0]:10.2e} {d[k][1]:10.2e}")
    sw = max(d[k][0] for k in SWITCH_KEYS if k in d)
    worst = max(v[0] for v in d.values())
    print(f"  worst relative deviation: switch times {sw:.2e}, all metrics {worst:.2e} (target 1e-6 at the "
          "default tolerance)")
    return loop, mr


if __name__ == "__main__":
    main()
