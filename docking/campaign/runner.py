"""Running a campaign: distinct points, skipping what is stored, executing the rest, the summary."""

from __future__ import annotations

import os
import pickle
import sys
import time
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import ConfigError
from .executors import _default_workers, _distributed, _execute, _run_dask, _run_local, check_scheduler_address
from .progress import _progress
from .spec import Campaign, _base_identity, _check_key, _check_value, _is_path, _run_key
from .store import _Store

# ------------------------------------------------------------------------------------------
# running
# ------------------------------------------------------------------------------------------
@dataclass
class CampaignSummary:
    """What a :func:`run_tasks` / :func:`run_campaign` call did.

    ``total`` distinct runs (repeated points run once: ``duplicates``), of which ``skipped``
    were already in the database and ``done`` ran now: ``succeeded + failed + errored``;
    ``claimed_elsewhere`` were being computed by another writer of the same database.
    ``keys[i]`` is the run key of ``tasks[i]``.
    """

    db: str
    total: int
    skipped: int
    done: int
    succeeded: int
    failed: int
    errored: int
    duplicates: int
    wall_time_s: float
    keys: list = field(repr=False, default_factory=list)
    claimed_elsewhere: int = 0

    @property
    def remaining(self):
        """Points not in the database after this call (claimed by another writer, or interrupted)."""
        return self.total - self.skipped - self.done

    def __str__(self):
        other = (f"; {self.claimed_elsewhere} being run by another campaign process on the same database "
                 "(not run here)" if self.claimed_elsewhere else "")
        return (f"{self.total} runs: {self.skipped} skipped (already in {self.db}), {self.done} done "
                f"({self.succeeded} ok, {self.failed} failed, {self.errored} errors) in {self.wall_time_s:.1f} s"
                + other)



def _fn_name(fn):
    return f"{getattr(fn, '__module__', '?')}.{getattr(fn, '__qualname__', repr(fn))}"


def _default_validate(base, overrides):
    from docking.scenario import load
    return load(base, overrides)


def _in_process(workers, scheduler=None, dask_local=None, executor=None):
    """Whether run_tasks with these arguments runs every point in the calling process."""
    return workers == 0 and scheduler is None and dask_local is None and executor is None


def _check_portable(cfg):
    """ConfigError if ``cfg`` names an entry registered by this process's own code (a script's
    ``register_controller``): campaign workers are separate processes that never ran it, and
    every run would fail there."""
    from docking import registry as R
    for reg, (table, key) in ((R.VESSELS, ("vessel", "preset")), (R.CONTACT_MODELS, ("quay", "model")),
                              (R.UNBERTHING_METHODS, ("unberthing", "method")),
                              (R.CONTROLLERS, ("control", "controller"))):
        name = cfg.get(table, {}).get(key)
        if reg.is_local(name):
            raise ConfigError(reg.key, f"{name!r} is registered in this process only, and campaign workers "
                                       f"are processes of their own: name it by a 'package.module:attribute' "
                                       f"reference (docs/own-controller.md, Campaigns and envelopes), or run "
                                       f"in-process (workers=0)")


def run_tasks(tasks, db, *, base, run_fn=None, workers=None, scheduler=None, dask_local=None,
              progress=True, retry_errors=False, campaign=None, validate=None, mp_context="spawn",
              executor=None, group=None):
    """Run a list of override dicts on one base scenario; write each finished run to ``db``.

    Parameters
    ----------
    tasks : iterable of dict
        ``{dotted key: value}`` per run. Points whose key (:func:`run_key`) is already in
        ``db`` are skipped (rows with status ``error`` too, unless ``retry_errors``).
    db : path
        SQLite file, created if missing.
    base : str or path
        Scenario name or TOML file given to the run function.
    run_fn : callable, optional
        ``run_fn(scenario, overrides) -> dict`` like :func:`docking.api.run_json` (the
        default). For process pools it must be picklable: a top-level function.
    workers : int, optional
        Local processes (default: the CPUs this process may use). ``0``: run in this
        process, one after the other (debugging, profiling).
    scheduler : str or distributed.Client, optional
        Run on Dask: a scheduler address (``"tcp://host:8786"``) or a connected Client.
    dask_local : int, optional
        Run on a ``distributed.LocalCluster`` with this many single-threaded worker processes.
    progress : bool or bar
        A tqdm bar on stderr: runs done of those to do, ok/failed/error counts, time left.
        An object with ``update(n)`` (a bar owned by the caller, e.g. the envelope's one bar
        over all its rounds) is advanced by every run, stored ones included, and left open.
    retry_errors : bool
        Run again the points recorded with status ``error``.
    campaign : Campaign or str, optional
        Name stored with each row (a Campaign also stores its spec in table ``campaigns``).
    validate : callable or bool, optional
        ``validate(base, overrides)`` raising ConfigError, called for every point to run
        before any runs. Default: with the default run function, the scenario loader
        (:func:`docking.scenario.load`), so a misspelt key fails at once, not once per run.
        ``False``: no check.
    executor : concurrent.futures.ProcessPoolExecutor, optional
        A pool from :func:`local_pool` to run on (and leave running) instead of starting one.
    mp_context : str
        Start method of local worker processes (default ``"spawn"``: safe with threads in
        this process, same on every OS).
    group : callable, optional
        ``group(overrides) -> hashable or None``. Local processes and Dask: the points to run with
        one value (not None) go to one worker as one job, run one after the other (at most
        :data:`docking.campaign.executors.MAX_GROUP` per job), so that what a run function keeps
        in its process between runs serves all of them (the envelope groups the methods of one
        wind point, :func:`docking.envelope.fast.departure_group`). The group's records are
        written when the whole job ends; an interrupted job's finished runs are not saved.
        In-process (``workers=0``) every point stays its own job.

    Returns
    -------
    CampaignSummary

    Raises
    ------
    ConfigError
        From ``validate``, before anything runs.
    KeyboardInterrupt
        After cancelling what has not started; every finished run is in ``db``.
    """
    t_start = time.perf_counter()
    check_executor(workers, scheduler, dask_local)
    default_fn = run_fn is None
    if default_fn:
        try:
            from docking.api import run_json as run_fn
        except ImportError as exc:
            raise ImportError(f"the default run function docking.api.run_json is not available ({exc}); "
                              "pass run_fn=") from exc
    if not callable(run_fn):
        raise TypeError(f"run_fn must be callable, got {run_fn!r}")
    if validate is None:
        validate = _default_validate if default_fn else False
    camp_name = campaign.name if isinstance(campaign, Campaign) else (campaign or "tasks")
    base = base.base if isinstance(base, Campaign) else base
    if isinstance(base, os.PathLike) or (isinstance(base, str) and _is_path(base)):
        base = str(Path(base).expanduser().resolve())
    base_id = _base_identity(base)

    # distinct points, in task order
    if isinstance(tasks, (str, bytes, Mapping)) or not hasattr(tasks, "__iter__"):
        raise ConfigError("tasks", f"must be a list of override dicts, got {type(tasks).__name__}")
    tasks = list(tasks)
    for i, t in enumerate(tasks):
        if not isinstance(t, Mapping):
            raise ConfigError(f"tasks[{i}]", f"must be a dict of dotted scenario keys to values, "
                                            f"got {type(t).__name__} {t!r:.60}")
    # a text value is read as docking.run reads it (a TOML value, else the text: '3' is 3), so that
    # '3' and 3.0 are one run with one key
    from ..scenario import parse_values
    tasks = [{_check_key(k): _check_value(k, v) for k, v in parse_values(t).items()} for t in tasks]
    keys = [_run_key(base_id, t) for t in tasks]
    points = {}
    for k, t in zip(keys, tasks):
        points.setdefault(k, t)

    store = _Store(db)
    try:
        if isinstance(campaign, Campaign):
            store.save_campaign(campaign)
        have = store.statuses()
        todo = [(k, t) for k, t in points.items()
                if k not in have or (retry_errors and have[k] == "error")]
        skipped = len(points) - len(todo)
        elsewhere = set()

        def claim(batch):
            """The items of ``batch`` this writer may compute (claimed); the others are stored
            meanwhile or claimed by another live writer (counted in ``elsewhere``)."""
            nonlocal skipped
            mine, other = store.claim([k for k, _ in batch], retry_errors=retry_errors)
            mine, other = set(mine), set(other)
            elsewhere.update(other)
            stored = [k for k, _ in batch if k not in mine and k not in other]
            skipped += len(stored)
            if bar is not None and stored:
                bar.update(len(stored))
            return [(k, t) for k, t in batch if k in mine]

        if validate and todo:
            in_process = _in_process(workers, scheduler, dask_local, executor)
            for _, t in todo:
                cfg = validate(base, t)
                if validate is _default_validate and not in_process:
                    _check_portable(cfg)
        counts = Counter()
        fn_name = _fn_name(run_fn)
        external = progress is not None and not isinstance(progress, bool) and hasattr(progress, "update")
        if external:
            bar = progress
            if skipped:
                bar.update(skipped)
        else:
            bar = _progress(progress, len(todo), camp_name, skipped)

        def handle(key, params, rec):
            store.write(key, camp_name, base, params, rec, fn_name)
            counts[rec["status"]] += 1
            if bar is not None:
                bar.update(1)
                if not external:
                    bar.set_postfix(ok=counts["ok"], failed=counts["failed"], error=counts["error"],
                                    left=len(todo) - sum(counts.values()), refresh=False)

        try:
            if not todo:
                pass
            elif scheduler is not None or dask_local is not None:
                _run_dask(claim(todo), run_fn, base, scheduler, dask_local, handle, bar, group=group)
            elif workers == 0:
                for i in range(0, len(todo), 8):                  # claim 8 at a time
                    for k, t in claim(todo[i:i + 8]):
                        handle(k, t, _execute(t, run_fn, base))
            else:
                try:
                    pickle.dumps(run_fn)
                except Exception as exc:
                    raise TypeError(f"run_fn {run_fn!r} cannot be sent to worker processes ({exc}); use a "
                                    "top-level function of an importable module, or workers=0, or Dask") from None
                n = min(workers or _default_workers(), len(todo))
                _run_local(todo, run_fn, base, n, mp_context, handle, executor, claim=claim, group=group)
            if elsewhere:            # a writer that died meanwhile left its claims: take them over
                again = [(k, points[k]) for k in elsewhere]
                elsewhere.clear()
                for k, t in claim(again):
                    handle(k, t, _execute(t, run_fn, base))
                if bar is not None and elsewhere:
                    bar.update(len(elsewhere))
        except KeyboardInterrupt as exc:
            if bar is not None and not external:
                bar.close()
            bar = None
            if not getattr(exc, "docking_reported", False):
                print(f"{camp_name}: interrupted; {sum(counts.values())} runs of this call are saved in {db} "
                      f"({skipped + sum(counts.values())} of {len(points)} in all): run again to finish the rest",
                      file=sys.stderr)
                exc.docking_reported = True                 # said once: callers need not say it again
            raise
        finally:
            if bar is not None and not external:
                bar.close()
    finally:
        store.close()
    return CampaignSummary(db=str(db), total=len(points), skipped=skipped, done=sum(counts.values()),
                           succeeded=counts["ok"], failed=counts["failed"], errored=counts["error"],
                           duplicates=len(tasks) - len(points), wall_time_s=time.perf_counter() - t_start,
                           keys=keys, claimed_elsewhere=len(elsewhere))


def check_executor(workers=None, scheduler=None, dask_local=None):
    """Refuse (ConfigError naming the argument) executor arguments :func:`run_tasks` cannot use:
    both a scheduler and ``dask_local``, ``dask_local`` < 1, ``workers`` < 0, a malformed
    scheduler address, Dask not installed where it is asked for."""
    if scheduler is not None and dask_local is not None:
        raise ConfigError("scheduler", "give scheduler or dask_local, not both")
    if dask_local is not None and (isinstance(dask_local, bool) or not isinstance(dask_local, int) or dask_local < 1):
        raise ConfigError("dask_local", f"must be a number of workers >= 1, got {dask_local!r}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 0):
        raise ConfigError("workers", f"must be an integer >= 0, got {workers!r}")
    if isinstance(scheduler, str) or (scheduler is not None and not hasattr(scheduler, "map")):
        check_scheduler_address(scheduler)
    if scheduler is not None or dask_local is not None:
        _distributed()                                     # ConfigError now if Dask is not installed


def run_campaign(campaign, db, **kwargs):
    """Run (or resume) a :class:`Campaign` into the SQLite file ``db``.

    Keyword arguments are those of :func:`run_tasks` (``workers``, ``run_fn``, ``scheduler``,
    ``dask_local``, ``progress``, ``retry_errors``, ``validate``, ``mp_context``).
    Returns a :class:`CampaignSummary`.
    """
    if isinstance(campaign, (str, os.PathLike)):
        campaign = Campaign.from_toml(campaign)
    return run_tasks(campaign.iter_tasks(), db, base=campaign.base, campaign=campaign, **kwargs)


