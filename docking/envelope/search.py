"""The time-domain envelope: direction-parallel bisection on ``wind.speed``, run as campaign rounds."""

from __future__ import annotations

import math
import time
from collections import Counter

from ..campaign.spec import DEFAULT_MAX_RUNS
from ..errors import ConfigError
from .balance import quasi_static
from .methods import DEFAULT_METHODS, _parse_speeds, parse_directions, parse_methods
from .operations import _op_verdict, _operation, operation_overrides
from .report import EnvelopeResult, EnvelopeRow


#: Most bisection rounds an envelope may take: (hi - lo) / 2**30 is below a micrometre per second
#: for any sane range, so a smaller ``tol`` is a typo, not a wish.
MAX_ROUNDS = 30
#: Speeds are rounded to this (m/s) so that run keys repeat exactly: the finest ``tol``.
SPEED_RESOLUTION = 1e-6


class _PoolCloser:
    def __init__(self, pool):
        self.pool = pool

    def close(self):
        self.pool.shutdown(wait=True)


class _Runner:
    """One run_tasks call per round; keeps a Dask client across rounds."""

    def __init__(self, base, db, run_fn, workers, scheduler, dask_local, progress, name, group=None):
        self.base, self.db, self.run_fn, self.workers, self.group = base, str(db), run_fn, workers, group
        self.progress, self.name = progress, name          # False, or one bar over the whole search
        self.own = []
        self.scheduler = scheduler
        if dask_local is not None or isinstance(scheduler, str):
            from ..campaign.executors import dask_client
            self.scheduler, self.own = dask_client(scheduler, dask_local)     # once for every round
        self.executed = 0
        self.keys = set()
        self.rounds = 0
        self.pool = None
        if self.scheduler is None and (workers is None or workers > 0):
            # one process pool for every round: workers start (and import scipy) once
            from ..campaign import local_pool
            self.pool = local_pool(workers)
            self.own.append(_PoolCloser(self.pool))

    def __call__(self, tasks):
        from ..campaign import load_results, run_tasks
        if not tasks:
            return []
        summ = run_tasks(tasks, self.db, base=self.base, run_fn=self.run_fn, workers=self.workers,
                         scheduler=self.scheduler, progress=self.progress, campaign=self.name,
                         validate=False, executor=self.pool, group=self.group)
        self.executed += summ.done
        self.rounds += 1
        self.keys.update(summ.keys)
        by_key = {r["key"]: r for r in load_results(self.db, keys=list(dict.fromkeys(summ.keys)), full=True)}
        return [by_key.get(k) for k in summ.keys]

    def close(self):
        for obj in reversed(self.own):
            obj.close()


def _wind_key(ov):
    """Sort key of a run's wind (direction, speed, gust seed and spectrum), then its other overrides."""
    return (float(ov.get("wind.direction_from", 0.0)), float(ov.get("wind.speed", 0.0)),
            str(ov.get("wind.spectrum", "")), str(ov.get("wind.seed", "")),
            repr(sorted((k, repr(v)) for k, v in ov.items())))


def _rounds(width, tol):
    """Bisection rounds until a bracket of ``width`` is at most ``tol`` wide."""
    if width <= tol * (1 + 1e-9):
        return 0
    return max(0, math.ceil(math.log2(width / tol) - 1e-9))


class _SearchBar:
    """The envelope's one progress bar (tqdm on stderr): runs done of an upper-bound total, ETA.

    run_tasks updates it for every run (executed or found in the database); the search lowers
    its total as brackets close (:meth:`set_total`)."""

    def __init__(self, name, total):
        from tqdm.auto import tqdm
        self.bar = tqdm(total=total, desc=name, unit="run", dynamic_ncols=True, smoothing=0.05)

    @property
    def n(self):
        return self.bar.n

    @property
    def total(self):
        return self.bar.total

    def update(self, k=1):
        self.bar.update(k)

    def set_postfix(self, **kw):
        self.bar.set_postfix(**kw)

    def write(self, text):
        self.bar.write(text)

    def set_total(self, total):
        total = max(int(total), self.bar.n)
        if total != self.bar.total:
            self.bar.total = total
            self.bar.refresh()

    def close(self):
        self.bar.close()


def _speed(v):
    return round(float(v), 6)             # SPEED_RESOLUTION


def envelope(base, directions_deg=None, methods=DEFAULT_METHODS, operation="unberthing", speeds=(0.0, 6.0),
             tol=0.1, seeds=None, db="envelope.db", workers=None, scheduler=None, dask_local=None, *,
             quantile=0.95, fixed=None, check_below=1, run_fn=None, progress=False, quasi=True,
             validate=None, max_runs=None, settle=True, share_prefix=True):
    """Capability envelope by direction-parallel bisection on ``wind.speed``.

    Parameters
    ----------
    base : str or path
        Scenario name or TOML file.
    directions_deg : sequence of float or str
        Where the wind comes from, degrees (``wind.direction_from``); default every 10 deg.
        A string ``"0:360:10"`` or ``"0,90"`` works too.
    methods : str or sequence
        Method specs (:func:`parse_method`), e.g. ``"UNB1:0.5,UNB1:adaptive,UNB2:SW1:ff"``.
    operation : {"unberthing", "holding", "berthing", "mission"}
        What success means (:data:`OPERATIONS`, docs/envelopes.md).
    speeds : (lo, hi)
        Bisection range of ``wind.speed``, m/s at the scenario's written scale.
    tol : float
        Bisection stops when the bracket is at most ``tol`` wide.
    seeds : int or sequence of int, optional
        Gusts: ``wind.spectrum = "norsok"`` with these ``wind.seed`` values (an int n: 0..n-1);
        a speed succeeds when at least ``quantile`` of the seeds do.
    db : path
        SQLite file of the runs (:mod:`docking.campaign`); a rerun resumes from it.
    workers, scheduler, dask_local
        As :func:`docking.campaign.run_tasks` (a LocalCluster is started once for all rounds).
    fixed : dict, optional
        Further overrides of every run (e.g. ``{"criteria.clear_within": 45}``); they win over
        the operation's defaults but not over its forced criteria or the method keys.
    check_below : int
        Monotonicity check: once a pair's bisection is done, also run this many speeds evenly
        spaced below its result (with the next round's midpoints); a failure there is reported in
        ``row.violations`` (the result is not changed).
    run_fn : callable, optional
        Run function (signature of :func:`docking.api.run_json`); for tests and benchmarks.
    validate : bool, optional
        Check every method's overrides with the scenario loader before anything runs
        (a bad key raises ConfigError naming it). Default: only with the default run function.
    quasi : bool
        Also compute the quasi-static envelope (:func:`quasi_static`).
    settle : bool
        With the default run function: stop each run once its verdict for the operation is
        settled (:mod:`docking.settle`) instead of simulating to ``sim.t_end``; the verdicts
        are those of full runs (``tests/docking/test_envelope_levers.py``). False: full runs.
    share_prefix : bool
        With the default run function: runs that differ only in the wind branch from one
        saved state at the wind onset, simulated once per worker, and the methods of one wind
        point from one saved state before the departure, run by one worker
        (:mod:`docking.envelope.fast`); checked, with a full run as fallback.
    max_runs : int, optional
        Refuse (ConfigError, before any run) an envelope whose upper bound of runs
        (pairs x seeds x (2 + bisection depth + check_below)) exceeds this; default
        :data:`docking.campaign.DEFAULT_MAX_RUNS`. The depth is at most :data:`MAX_ROUNDS`.

    Returns
    -------
    EnvelopeResult
    """
    t0 = time.perf_counter()
    op = _operation(operation)
    directions = parse_directions(directions_deg if directions_deg is not None else "0:360:10")
    meths = parse_methods(methods)
    lo, hi = _parse_speeds(speeds)
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not (math.isfinite(tol) and tol > 0):
        raise ConfigError("tol", f"must be a number > 0 m/s, got {tol!r}")
    if not (isinstance(quantile, (int, float)) and 0.0 < quantile <= 1.0):
        raise ConfigError("quantile", f"must be in (0, 1], got {quantile!r}")
    if isinstance(check_below, bool) or not isinstance(check_below, int) or check_below < 0:
        raise ConfigError("check_below", f"must be an integer >= 0, got {check_below!r}")
    if max_runs is None:
        max_runs = DEFAULT_MAX_RUNS
    if isinstance(max_runs, bool) or not isinstance(max_runs, int) or max_runs < 1:
        raise ConfigError("max_runs", f"must be an integer >= 1, got {max_runs!r:.60}")
    if seeds is not None:
        if isinstance(seeds, bool) or not (isinstance(seeds, int) or hasattr(seeds, "__iter__")):
            raise ConfigError("seeds", f"must be a number of seeds or a list of seeds, got {seeds!r:.60}")
        if isinstance(seeds, int):
            if not 1 <= seeds <= max_runs:
                raise ConfigError("seeds", f"must be a number of seeds in 1..{max_runs} (max_runs), got {seeds}")
            seeds = list(range(seeds))
        else:
            try:
                seeds = [int(s) for s in seeds]
            except (TypeError, ValueError, OverflowError):
                raise ConfigError("seeds", "must be non-negative integers") from None
        if not seeds or any(s < 0 for s in seeds):
            raise ConfigError("seeds", "must be >= 1 seed, each a non-negative integer")
    # bounds decided up front: rounds from the bisection depth, runs from the pairs
    if tol < SPEED_RESOLUTION:
        raise ConfigError("tol", f"must be >= {SPEED_RESOLUTION:g} m/s (speeds are resolved to that), got {tol:g}")
    depth = _rounds(hi - lo, tol)
    if depth > MAX_ROUNDS:
        raise ConfigError("tol", f"{tol:g} m/s on [{lo:g}, {hi:g}] needs {depth} bisection rounds, more than "
                                 f"{MAX_ROUNDS}: give tol >= {(hi - lo) / 2 ** MAX_ROUNDS:.3g} m/s")
    bound = len(meths) * len(directions) * (1 if seeds is None else len(seeds)) \
        * (2 + depth + check_below)
    if bound > max_runs:
        raise ConfigError("max_runs", f"the envelope may need up to {bound:,} runs, more than the limit "
                                      f"{max_runs:,}; give max_runs={bound} (--max-runs {bound}) to run it anyway")
    from ..campaign.runner import _check_portable, _in_process, check_executor
    from ..campaign.store import check_db_path
    check_executor(workers, scheduler, dask_local)
    check_db_path(db)
    defaults, forced = operation_overrides(op, base)
    fixed = dict(fixed or {})
    swept = ("wind.speed", "wind.direction_from") + (("wind.seed", "wind.spectrum") if seeds is not None else ())
    for where, ov in [("fixed", fixed)] + [(f"methods[{m.label}]", m.overrides) for m in meths]:
        for k in swept:
            if k in ov:
                raise ConfigError(f"{where}.{k}", "is set by the envelope for each run from its "
                                                  "speeds, directions (and seeds); give those instead")
    from ..scenario import load
    if validate is None:
        validate = run_fn is None
    if validate:
        # the base and the fixed keys once, at the top of the speed range (a speed the scenario
        # refuses, e.g. above its vessel's scale limit, is refused here, not run as a failure)
        try:
            load(base, {**defaults, **fixed, **forced, "wind.speed": _speed(hi)})
        except ConfigError as exc:
            if exc.field == "wind.speed":
                raise ConfigError("speeds", f"the top of the range, {hi:g} m/s: {exc.problem}") from None
            raise
    per_method = {}
    in_process = _in_process(workers, scheduler, dask_local)
    for m in meths:
        ov = {**defaults, **fixed, **m.overrides, **forced}
        if validate:
            try:
                cfg = load(base, ov)                # bad keys/values fail here, once
                if not in_process:
                    _check_portable(cfg)            # a script's registration: unknown to the workers
            except ConfigError as exc:
                raise ConfigError(f"methods[{m.label}].{exc.field}", exc.problem) from None
        per_method[m.label] = ov

    def tasks_at(label, d, v):
        ov = dict(per_method[label])
        # no wind: the direction (and the gusts) do not matter -> one shared run per method
        ov["wind.direction_from"] = float(d) if v > 0 else 0.0
        ov["wind.speed"] = _speed(v)
        if seeds is None:
            return [ov]
        if v == 0:
            return [{**ov, "wind.spectrum": "none"}]
        return [{**ov, "wind.spectrum": "norsok", "wind.seed": s} for s in seeds]

    # the force balance first (milliseconds): a method it cannot model is refused before any run
    qs = quasi_static(base, directions, meths, op.name, (lo, hi), fixed=fixed) if quasi else None
    name = f"envelope:{op.name}"
    per_point = 1 if seeds is None else len(seeds)
    pairs = [(m.label, d) for m in meths for d in directions]
    # one bar over the whole search; its total is an upper bound (every pair bisected to the full
    # depth, every check run), lowered after each round as brackets close
    bar = _SearchBar(name, len(pairs) * per_point * (2 + depth + check_below)) if progress else None
    group = None
    if run_fn is None and (settle or share_prefix):
        import functools

        from . import fast
        run_fn = functools.partial(fast.run_json, judged=tuple(op.judged) if settle else None,
                                   settle=bool(settle), share_prefix=bool(share_prefix))
        if share_prefix and fast.GROUP_DEPARTURES:
            # the methods of one wind point go to one worker, which simulates their departure prefix once
            group = functools.partial(fast.departure_group, base)
    runner = _Runner(base, db, run_fn, workers, scheduler, dask_local, bar if bar is not None else False, name,
                     group=group)
    rows = {}
    state = {}
    try:
        def evaluate(points):
            """points: [(label, d, v)] -> {(label, d, v): (fraction, criterion, text, n)}"""
            tasks, owner = [], []
            for p in points:
                ts = tasks_at(*p)
                tasks += ts
                owner += [p] * len(ts)
            # the same wind for several methods one after another: a worker that runs two of them
            # shares their simulation up to departure (docking.envelope.fast, departure prefix)
            order = sorted(range(len(tasks)), key=lambda i: _wind_key(tasks[i]))
            sent = runner([tasks[i] for i in order])
            res = [None] * len(tasks)
            for i, row in zip(order, sent):
                res[i] = row
            # aggregate in task order (a point's seeds as tasks_at lists them): the reported criterion
            # and text of a point do not depend on the order the runs were sent in
            acc = {}
            for p, row in zip(owner, res):
                acc.setdefault(p, []).append(_op_verdict(row, op.judged))
            out = {}
            for p, vs in acc.items():
                frac = sum(1 for v in vs if v[0]) / len(vs)
                crits = Counter(v[1] for v in vs if not v[0])
                crit = crits.most_common(1)[0][0] if crits else None
                text = next((v[2] for v in vs if not v[0] and v[1] == crit), None)
                out[p] = (frac, crit, text, len(vs))
            return out

        ok = lambda frac: frac >= quantile - 1e-12        # noqa: E731

        def refine():
            """New upper bound of the bar: runs so far + what the open brackets and checks may still need."""
            if bar is None:
                return
            left = 0
            for p in pairs:
                s = state[p]
                if s.get("status") == "bracketed" and p in active:
                    left += _rounds(s["hi"] - s["lo"], tol)
                if s.get("status") != "below_range" and p not in checked:
                    left += check_below
            bar.set_total(bar.n + left * per_point)
        for p in pairs:
            state[p] = {"lo": lo, "hi": hi, "lo_ok": None, "hi_info": None, "lo_frac": None, "runs": 0}
        # round 0: both ends of the range
        first = evaluate([(lab, d, v) for (lab, d) in pairs for v in (lo, hi)])
        active = []
        for p in pairs:
            s = state[p]
            flo, fhi = first[(*p, lo)], first[(*p, hi)]
            s["runs"] += flo[3] + fhi[3]
            if not ok(flo[0]):
                s.update(status="below_range", speed=None, first_fail=lo, info=flo, frac_ok=None)
            elif ok(fhi[0]):
                s.update(status="above_range", speed=hi, first_fail=None, info=None, frac_ok=fhi[0])
            else:
                s.update(status="bracketed", info=fhi, frac_ok=flo[0])
                active.append(p)
        # the monotonicity checks below a pair's result (check_below): the result of a pair is final
        # once its bracket closes, and its checks do not feed the bisection, so they go with the
        # next round's midpoints (the same wind as another pair's midpoint is then one departure
        # prefix, docking.envelope.fast) instead of a round of their own at the end
        viol = {p: [] for p in pairs}
        checked = set()              # pairs whose checks have run (or that have none): out of the bar's bound

        def checks_of(done):
            out = []
            for p in done:
                top = state[p]["speed"]
                mine = []
                if check_below and top:
                    for k in range(1, check_below + 1):
                        v = _speed(lo + (top - lo) * k / (check_below + 1))
                        if v > lo:
                            mine.append((*p, v))
                if not mine:
                    checked.add(p)
                out += mine
            return out

        def record_checks(checks, res):
            for c in checks:
                r = res[c]
                state[c[:2]]["runs"] += r[3]
                checked.add(c[:2])
                if not ok(r[0]):
                    viol[c[:2]].append((c[2], r[0], r[1]))

        pending = checks_of([p for p in pairs if state[p]["status"] != "bracketed"])
        refine()
        while active:
            still = [p for p in active if state[p]["hi"] - state[p]["lo"] > tol * (1 + 1e-9)]
            mids = {p: _speed(0.5 * (state[p]["lo"] + state[p]["hi"])) for p in still}
            # speeds are rounded to SPEED_RESOLUTION: a bracket that cannot split further is done
            still = [p for p in still if state[p]["lo"] < mids[p] < state[p]["hi"]]
            kept = set(still)
            done = [p for p in active if p not in kept]
            for p in done:
                s = state[p]
                s["speed"], s["first_fail"] = s["lo"], s["hi"]
            pending += checks_of(done)
            active = still
            if not active:
                break
            res = evaluate([(*p, mids[p]) for p in active] + pending)
            record_checks(pending, res)
            pending = []
            for p in active:
                s, v = state[p], mids[p]
                r = res[(*p, v)]
                s["runs"] += r[3]
                if ok(r[0]):
                    s["lo"], s["frac_ok"] = v, r[0]
                else:
                    s["hi"], s["info"] = v, r
            refine()
        if pending:
            record_checks(pending, evaluate(pending))
        for m in meths:
            for i, d in enumerate(directions):
                s = state[(m.label, d)]
                info = s["info"]
                rows[(m.label, d)] = EnvelopeRow(
                    method=m.label, direction_from=d, speed=s["speed"], first_fail=s["first_fail"],
                    status=s["status"], limited_by=info[1] if info else None,
                    failure=info[2] if info else None, fraction_at_speed=s["frac_ok"],
                    fraction_at_fail=info[0] if info else None,
                    quasi_static=qs[m.label][i][0] if qs else None,
                    quasi_static_limit=qs[m.label][i][1] if qs else None,
                    violations=viol[(m.label, d)], runs=s["runs"])
    finally:
        runner.close()
        if bar is not None:
            bar.close()
    from ..closed_loop import PRESET_SCALE
    cfg = load(base)
    fsf = math.sqrt(PRESET_SCALE[cfg["vessel"]["preset"]])
    return EnvelopeResult(operation=op.name, base=str(base), directions=directions,
                          methods=[m.label for m in meths], speeds=(lo, hi), tol=float(tol), seeds=seeds,
                          quantile=float(quantile), rows=[rows[(m.label, d)] for m in meths for d in directions],
                          runs_total=len(runner.keys), runs_executed=runner.executed, rounds=runner.rounds,
                          wall_time_s=time.perf_counter() - t0, full_scale_factor=fsf, db=str(db))


