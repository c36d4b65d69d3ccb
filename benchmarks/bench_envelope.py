"""Wall time of a capability envelope (docking.envelope): the issue's target is a 1,000-run
envelope (36 directions, bisection on wind speed, one method) in under 60 s on 2 cores.

Run: ``python benchmarks/bench_envelope.py`` (from the repository root).

Part 1, machinery: the full 1,000-run envelope (36 directions x 4 gust seeds x 7 speeds,
bisection on [0, 6] m/s to 0.1 m/s) with a fake run function of a fixed CPU cost
(``tests.docking.campaign_fakes.busy_run``, ``--cost-ms``, default 20 ms): in-process,
1 and 2 local processes, Dask LocalCluster of 2 (start-up included). This measures the
rounds (one ``run_tasks`` call each: a fresh process pool per round), SQLite and transport,
not the simulation.

Part 2, real runs: a fraction of the real envelope (``--real-directions`` directions of
``UNB2:SW1`` on the thesis scenario, bisection to ``--real-tol``) with 1 and 2 local workers,
then the 1,000-run wall time extrapolated from the measured runs/s and per-round cost.
``--skip-real`` / ``--skip-fake`` leave a part out.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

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
    ap.add_argument("--skip-real", action="store_true")
    ap.add_argument("--skip-fake", action="store_true")
    ap.add_argument("--no-dask", action="store_true")
    a = ap.parse_args(argv)
    print(f"CPUs available: {len(os.sched_getaffinity(0)) if hasattr(os, 'sched_getaffinity') else os.cpu_count()}")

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
        nd = a.real_directions
        dirs = [round(360.0 * k / nd, 6) for k in range(nd)]
        kw = dict(base=BASE, directions_deg=dirs, methods="UNB2:SW1", speeds=(0.0, 6.0), tol=a.real_tol,
                  check_below=0)
        print(f"\n2) real runs (docking.api.run_json): {nd} directions of UNB2:SW1 on {BASE}, tol {a.real_tol:g}")
        print(f"{'backend':34s} {'runs':>5s} {'rounds':>6s} {'wall s':>7s} {'runs/s':>7s} {'speed-up':>8s}")
        walls = {}
        for n in (1, 2):
            res, wall = timed(workers=n, **kw)
            walls[n] = (res, wall)
            sp = f"{walls[1][1] / wall:.2f}x"
            print(f"{'local processes, ' + str(n) + ' worker(s)':34s} {res.runs_total:5d} {res.rounds:6d} "
                  f"{wall:7.2f} {res.runs_total / wall:7.2f} {sp:>8s}")
        res, wall = walls[2]
        rate = res.runs_total / wall
        # 1,000 runs in ~8 rounds (round 0 + 6 halvings + a check); a pool start-up per round
        est = 1000 / rate
        print(f"\nextrapolated 1,000-run envelope on 2 workers: {est:.0f} s at {rate:.2f} runs/s "
              f"(target 60 s needs {1000 / 60:.1f} runs/s, i.e. {2 * 60 / 1000:.2f} CPU-s per run)")


if __name__ == "__main__":
    main()
