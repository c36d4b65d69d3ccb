"""Wall time of a capability envelope (docking.envelope): the issue's target is a 1,000-run
envelope (36 directions x methods, bisection on wind speed) in at most 30 s on 2 cores (issue 12).

Run: ``python benchmarks/bench_envelope.py`` (from the repository root).

Part 1, machinery: the full 1,000-run envelope (36 directions x 4 gust seeds x 7 speeds,
bisection on [0, 6] m/s to 0.1 m/s) with a fake run function of a fixed CPU cost
(``tests.docking.campaign_fakes.busy_run``, ``--cost-ms``, default 20 ms): in-process,
1 and 2 local processes, Dask LocalCluster of 2 (start-up included). This measures the
rounds (one ``run_tasks`` call each: a fresh process pool per round), SQLite and transport,
not the simulation.

Part 2, real runs: a real envelope (``--real-directions`` directions x ``--real-methods`` on
the thesis scenario, unberthing, bisection to ``--real-tol``, ``--workers`` local workers) with
the speed levers off (full runs: the baseline, measured in the same run), the settled stop only,
the shared prefix only, and both (the default): wall, runs/s, CPU-s per run (the workers'
rusage), the 1,000-run time projected from runs/s, the largest worker's RSS, whether the
envelope (speed and first failing speed per pair) is identical to the baseline's; then the
memory of one run (tracemalloc peak).
``--skip-real`` / ``--skip-fake`` leave a part out. With ``--workers 2`` part 2 adds the default
levers on 1 worker (the throughput curve over workers).

``--against TREE`` runs only the README figure's envelope command, here and then in the checkout
TREE of another commit (``git worktree add /tmp/old <commit>``), and prints both walls and run counts.

Part 3 (``--figure``): the README figure's whole envelope (5 methods x 36 directions, tol 0.1 m/s),
levers on, and with ``--figure-baseline`` also off, with ``--figure-no-group`` also on but without
grouping the methods of one wind point into one job, measured in the same run.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from docking.envelope import envelope  # noqa: E402
from tests.docking.campaign_fakes import busy_run  # noqa: E402

BASE = "s2_unb1_reset05"


def timed(**kw):
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        res = envelope(db=os.path.join(d, "bench.db"), progress=False, quasi=False, **kw)
        wall = time.perf_counter() - t0
    return res, wall


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cost-ms", type=float, default=20.0, help="fake run cost (default 20 ms)")
    ap.add_argument("--real-directions", type=int, default=12, help="directions of the real fraction (12)")
    ap.add_argument("--real-tol", type=float, default=1.5, help="bisection tolerance of the real fraction (1.5)")
    ap.add_argument("--real-methods", default="UNB1:0.5,UNB2:SW1", help="methods of the real envelope")
    ap.add_argument("--workers", type=int, default=2, help="local workers of the real envelope (2; 0: in-process, "
                    "CPU-s per run without worker start-up)")
    ap.add_argument("--quick", action="store_true", help="real part: only levers off and both on")
    ap.add_argument("--skip-real", action="store_true")
    ap.add_argument("--skip-fake", action="store_true")
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument("--figure", action="store_true", help="part 3: the README figure's whole envelope (~600 runs)")
    ap.add_argument("--figure-baseline", action="store_true", help="part 3 also with the levers off (baseline)")
    ap.add_argument("--figure-no-group", action="store_true",
                    help="part 3 also with the levers on but the runs of one wind point not grouped into one "
                         "job (docking.envelope.fast.GROUP_DEPARTURES = False)")
    ap.add_argument("--figure-step", type=float, default=10.0,
                    help="part 3: direction step, deg (10: the figure, 539 runs; 5: 72 directions, ~1,085 runs)")
    ap.add_argument("--against", metavar="TREE",
                    help="only run the README figure's envelope command (docking envelope, 539 runs) here and "
                         "in the checkout TREE of another commit, one after the other: wall and runs of each")
    a = ap.parse_args(argv)
    if a.against is not None:
        return against(a.against, a.workers)
    print(f"CPUs available: {len(os.sched_getaffinity(0)) if hasattr(os, 'sched_getaffinity') else os.cpu_count()}; "
          f"PYTHONHASHSEED {os.environ.get('PYTHONHASHSEED', 'random')} (the workers inherit it)")

    if not a.skip_fake:
        cost = a.cost_ms / 1000.0
        kw = dict(base=BASE, directions_deg=list(range(0, 360, 10)), methods="UNB2:SW1", speeds=(0.0, 6.0),
                  tol=0.1, seeds=4, check_below=0, run_fn=busy_run, fixed={"fake.cost_s": cost},
                  operation="mission")        # the fake reports only `failure`, judged by mission
        print(f"\n1) 1,000-run envelope machinery: 36 directions x 4 seeds, fake run of {a.cost_ms:g} ms CPU")
        print(f"{'backend':34s} {'runs':>5s} {'rounds':>6s} {'wall s':>7s} {'runs/s':>7s} {'speed-up':>8s} "
              f"{'over ideal':>10s}")
        rows = [("in-process, workers=0", dict(workers=0), 1), ("local processes, 1 worker", dict(workers=1), 1),
                ("local processes, 2 workers", dict(workers=2), 2)]
        if not a.no_dask:
            rows.append(("Dask LocalCluster(2), start-up incl.", dict(dask_local=2), 2))
        base_wall = None
        for name, extra, n in rows:
            res, wall = timed(**kw, **extra)
            if extra.get("workers") == 1:
                base_wall = wall
            ideal = res.runs_total * cost / n
            sp = f"{base_wall / wall:.2f}x" if base_wall else "-"
            print(f"{name:34s} {res.runs_total:5d} {res.rounds:6d} {wall:7.2f} {res.runs_total / wall:7.1f} "
                  f"{sp:>8s} {100 * (wall / ideal - 1):+9.0f}%")

    if not a.skip_real:
        real(a)
    if a.figure:
        figure(a)


def against(tree, workers):
    """The figure's envelope command (``FIGURE_ARGS``) in this checkout, then in the checkout ``tree``
    (another commit), each in a fresh process with its own database: a baseline measured in the
    same run. Prints the wall time and the number of runs of each and their ratio."""
    import sqlite3
    import subprocess
    if not os.path.isdir(os.path.join(tree, "docking")):
        raise SystemExit(f"bench_envelope: --against must be a checkout holding docking/, got {tree!r}")
    here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for k, root in enumerate((here, tree)):
            db, out = os.path.join(d, f"{k}.db"), os.path.join(d, f"out{k}")
            env = dict(os.environ, PYTHONPATH=os.path.abspath(root))
            t0 = time.perf_counter()
            r = subprocess.run([sys.executable, "-m", "docking.cli", *FIGURE_ARGS, "--workers", str(workers),
                                "--db", db, "--out", out], cwd=root, env=env, capture_output=True, text=True)
            wall = time.perf_counter() - t0
            if r.returncode != 0:
                raise SystemExit(f"bench_envelope: --against: the envelope failed in {root}: "
                                 f"{(r.stderr.strip().splitlines() or ['?'])[-1]}")
            with sqlite3.connect(db) as c:
                runs = c.execute("select count(*) from runs").fetchone()[0]
            rows.append((os.path.abspath(root) if k else "this checkout", wall, runs))
    print(f"the README figure's envelope (docking {' '.join(FIGURE_ARGS)} --workers {workers})")
    for name, wall, runs in rows:
        print(f"  {name:40s} {wall:7.1f} s wall, {runs:5d} runs, {1000 * wall / runs:6.1f} s per 1,000 runs")
    print(f"  wall ratio: {rows[0][1] / rows[1][1]:.3f}  (< 1: this checkout is faster)")


#: The README's unberthing rose (docs/envelopes.md): 5 methods x 36 directions, tol 0.1 m/s.
FIGURE = dict(base=BASE, directions_deg=[float(d) for d in range(0, 360, 10)],
              methods="UNB1:0.5,UNB1:0.1,UNB1:adaptive,UNB2:SW1,UNB2:SW1:ff", speeds=(0.0, 6.0), tol=0.1,
              check_below=1)                    # the CLI's default, as the figure was made

#: ``FIGURE`` as a command line (``--against``): every version of the CLI since the figure takes it.
FIGURE_ARGS = ["envelope", FIGURE["base"], "--operation", "unberthing", "--methods", FIGURE["methods"],
               "--directions", "0:360:10", "--speeds", "{:g}:{:g}".format(*FIGURE["speeds"]),
               "--tol", f"{FIGURE['tol']:g}", "--no-progress"]


def figure(a):
    """Part 3: the README figure's whole envelope, levers on (and off with --figure-baseline)."""
    if not (0.0 < a.figure_step <= 360.0):
        raise SystemExit(f"bench_envelope: --figure-step must be in (0, 360] deg, got {a.figure_step:g}")
    nd = int(round(360.0 / a.figure_step))
    print(f"\n3) the README figure's envelope (5 methods x {nd} directions, unberthing, tol 0.1 m/s, "
          f"{a.workers} local workers)")
    print(f"{'levers':30s} {'runs':>5s} {'rounds':>6s} {'wall s':>7s} {'runs/s':>7s} {'CPU-s/run':>9s} "
          f"{'1,000 runs':>10s} {'x base':>7s}")
    rows = [("both (default)", dict(settle=True, share_prefix=True))]
    if a.figure_no_group:
        rows.insert(0, ("both, runs not grouped", dict(settle=True, share_prefix=True, _group=False)))
    if a.figure_baseline:
        rows.insert(0, ("off (full runs, baseline)", dict(settle=False, share_prefix=False)))
    kw = dict(FIGURE)
    if a.figure_step != 10.0:
        kw["directions_deg"] = [float(d) for d in np.arange(0.0, 360.0, a.figure_step)]
    base = None
    from docking.envelope import fast
    for name, lev in rows:
        lev = dict(lev)
        fast.GROUP_DEPARTURES = lev.pop("_group", True)
        try:
            res, wall, cpu, _ = _timed_cpu(**kw, workers=a.workers, **lev)
        finally:
            fast.GROUP_DEPARTURES = True
        n = res.runs_total
        base = base or wall
        print(f"{name:30s} {n:5d} {res.rounds:6d} {wall:7.1f} {n / wall:7.2f} {cpu / max(n, 1):9.3f} "
              f"{1000 * wall / n:9.0f}s {base / wall:6.2f}x")


def _cpu_children():
    import resource
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime, r.ru_maxrss


def _timed_cpu(**kw):
    import resource
    c0, _ = _cpu_children()
    p0 = time.process_time()
    res, wall = timed(**kw)
    own = time.process_time() - p0
    c1, rss = _cpu_children()
    if kw.get("workers") == 0:            # in-process: this process's CPU and RSS
        return res, wall, own, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return res, wall, c1 - c0, rss


def real(a):
    """Part 2: a real envelope with the levers off (baseline) and on, in the same run."""
    import tracemalloc

    from docking.envelope import fast
    from docking.envelope.operations import OPERATIONS, operation_overrides
    nd = a.real_directions
    dirs = [round(360.0 * k / nd, 6) for k in range(nd)]
    kw = dict(base=BASE, directions_deg=dirs, methods=a.real_methods, speeds=(0.0, 6.0), tol=a.real_tol,
              check_below=0, workers=a.workers)
    print(f"\n2) real envelope: {nd} directions x {a.real_methods} on {BASE}, unberthing, bisection on [0, 6] m/s "
          f"to {a.real_tol:g} m/s, {a.workers} local worker(s); every configuration the same envelope")
    print(f"{'levers':30s} {'runs':>5s} {'wall s':>7s} {'runs/s':>7s} {'CPU-s/run':>9s} {'x base':>7s} "
          f"{'1,000 runs':>10s} {'worker RSS':>10s} {'same env.':>9s}")
    configs = [("off (full runs, baseline)", dict(settle=False, share_prefix=False)),
               ("settled stop", dict(settle=True, share_prefix=False)),
               ("shared prefix", dict(settle=False, share_prefix=True)),
               ("both (default)", dict(settle=True, share_prefix=True))]
    if a.quick:
        configs = [configs[0], configs[-1]]
    if a.workers > 1:
        # the throughput curve over workers: the default levers on 1 worker beside the rows above
        configs.append(("both, 1 worker", dict(settle=True, share_prefix=True, workers=1)))
    if a.workers == 0 and not a.quick:
        # in-process only (a module switch): the shared prefix without its second level
        configs.insert(3, ("both, no departure prefix", dict(settle=True, share_prefix=True, _dep=False)))
    base = None
    for name, lev in configs:
        lev = dict(lev)
        fast.DEPARTURE_PREFIX = lev.pop("_dep", True)
        fast._CACHE.clear()
        fast._DEP_CACHE.clear()
        res, wall, cpu, rss = _timed_cpu(**{**kw, **lev})
        fast.DEPARTURE_PREFIX = True
        speeds = [(r.method, r.direction_from, r.speed, r.first_fail) for r in res.rows]
        if base is None:
            base = (wall, speeds)
        n = res.runs_total
        same = "yes" if speeds == base[1] else "NO"
        print(f"{name:30s} {n:5d} {wall:7.2f} {n / wall:7.2f} {cpu / max(n, 1):9.3f} {base[0] / wall:6.2f}x "
              f"{1000 * wall / n:9.0f}s {rss / 1024:8.0f}MB {same:>9s}")
    print("1,000 runs: wall scaled linearly from this envelope's runs/s (the same rounds structure); "
          "target <= 30 s (stretch 10 s). worker RSS: largest worker's max resident set. CPU-s/run includes "
          "the workers' start-up (imports) and each worker's prefixes.")

    # memory of one run (in-process, tracemalloc peak of Python allocations)
    defaults, forced = operation_overrides("unberthing", BASE)
    ov = {**defaults, **forced, "wind.speed": 3.0, "wind.direction_from": 90.0}
    judged = OPERATIONS["unberthing"].judged
    for name, lev in (("full run", dict(settle=False, share_prefix=False)),
                      ("levers on (prefix cached)", dict(settle=True, share_prefix=True))):
        fast.run(BASE, ov, judged=judged, **lev)            # warm the prefix cache and imports
        tracemalloc.start()
        t0 = time.process_time()
        fast.run(BASE, ov, judged=judged, **lev)
        cpu = time.process_time() - t0
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        print(f"one run, {name:26s}: peak Python allocations {peak / 2**20:6.1f} MiB, "
              f"CPU {cpu:.3f} s (under tracemalloc)")
    cache = sum(sol.x.nbytes + sol.t.nbytes for (_, sol) in fast._CACHE.values())
    print(f"prefix cache of this process: {len(fast._CACHE)} prefix(es), {cache / 2**20:.2f} MiB of samples")


if __name__ == "__main__":
    main()
