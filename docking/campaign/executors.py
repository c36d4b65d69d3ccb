"""Where runs execute: one run in a worker, local process pools, Dask."""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import re
import socket
import sys
import threading
import time
import traceback
import uuid
from collections import Counter, deque
from concurrent.futures.process import BrokenProcessPool

from ..errors import ConfigError
from .store import _jsonable

_MAX_WORKER_DEATHS = 3            # a task in flight when a worker died this often is recorded as an error


def _type_name(exc):
    t = type(exc)
    return t.__qualname__ if t.__module__ == "builtins" else f"{t.__module__}.{t.__qualname__}"


def _execute(overrides, run_fn, base):
    """Run one point; never raises an Exception (a run's error becomes its record)."""
    t0, started = time.perf_counter(), time.time()
    rec = {"worker": f"{socket.gethostname()}:{os.getpid()}", "started_at": started}
    try:
        res = run_fn(base, dict(overrides))
        if not isinstance(res, dict):
            raise TypeError(f"run function returned {type(res).__name__}, expected a dict")
        res = _jsonable(res)
        rec.update(status="ok" if res.get("success") else "failed", result=res)
    except Exception as exc:                               # noqa: BLE001 -- recorded, by design
        rec.update(status="error", result=None, error_type=_type_name(exc), error=str(exc),
                   traceback=traceback.format_exc())
    rec["wall_time_s"] = time.perf_counter() - t0
    rec["finished_at"] = time.time()
    return rec


def _error_record(exc, error_type=None):
    now = time.time()
    return {"status": "error", "result": None, "error_type": error_type or _type_name(exc),
            "error": str(exc), "traceback": "".join(traceback.format_exception(exc)),
            "wall_time_s": None, "started_at": None, "finished_at": now, "worker": None}


def _watch_parent(ppid):
    """Worker initializer: exit when the campaign process is gone (e.g. SIGKILL), not idle forever."""
    def watch():
        while True:
            time.sleep(0.5)
            if os.getppid() != ppid:
                os._exit(70)
    threading.Thread(target=watch, daemon=True, name="campaign-parent-watch").start()



def _default_workers():
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):                      # pragma: no cover (macOS, Windows)
        return os.cpu_count() or 1



def local_pool(workers=None, mp_context="spawn"):
    """A process pool like the one :func:`run_tasks` starts, to pass as ``executor=`` to many calls
    (e.g. the rounds of an envelope's bisection) so the workers start, and import scipy, once.
    The caller shuts it down (``with local_pool(2) as pool: ...``)."""
    ctx = multiprocessing.get_context(mp_context) if mp_context else None
    return cf.ProcessPoolExecutor(max_workers=workers or _default_workers(), mp_context=ctx,
                                  initializer=_watch_parent, initargs=(os.getpid(),))


def _terminate_workers(pool):
    """Ctrl-C: end the pool's worker processes now. Without this, the interpreter's exit handler of
    concurrent.futures joins workers that may still be starting up or inside a run, and the
    interrupted command can wait for minutes. (``ProcessPoolExecutor.terminate_workers`` exists only
    from Python 3.14; ``_processes`` is the executor's own table of its processes.)"""
    stop = getattr(pool, "terminate_workers", None)
    if stop is not None:                                   # pragma: no cover - Python >= 3.14
        stop()
        return
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        try:
            proc.terminate()
        except Exception:                                  # pragma: no cover - already gone
            pass


def _execute_group(items, run_fn, base):
    """Run the points ``items`` one after the other in this process (a group of :func:`_run_local`)."""
    return [_execute(t, run_fn, base) for t in items]


def _hand_over(job, recs, handle):
    """``handle(key, task, record)`` for every item of ``job`` (a group of (key, task), :func:`_groups`)
    with its record of ``recs`` (:func:`_execute_group`'s list, in the job's order)."""
    for (k, t), rec in zip(job, recs):
        handle(k, t, rec)


def _job_records(fut, job, fatal=()):
    """The records of the finished future ``fut`` of ``job``: its result, or, if it raised (a task that
    cannot be pickled, Dask's KilledWorker, (de)serialisation errors), that error's record for every
    item; None if it was cancelled. The exception types ``fatal`` are raised instead."""
    try:
        return fut.result()
    except fatal:
        raise
    except cf.CancelledError:
        return None
    except Exception as exc:
        return [_error_record(exc)] * len(job)


#: s: how often :func:`_run_local` looks for jobs of a shared pool that its owner cancelled.
_CANCEL_POLL_S = 1.0

#: Most runs one group of :func:`_run_local` may hold: a bigger group is cut into parts of this size
#: (so that no worker is left with a long tail while the others idle).
MAX_GROUP = 16


def _groups(items, group):
    """``items`` ([(key, task)]) as a list of groups (lists), each the items of one ``group(task)``
    value in first-seen order (at most :data:`MAX_GROUP` each); items whose value is None, or all
    items without ``group``, stand alone."""
    if group is None:
        return [[it] for it in items]
    out, where = [], {}
    for it in items:
        g = group(it[1])
        if g is None:
            out.append([it])
            continue
        i = where.get(g)
        if i is None or len(out[i]) >= MAX_GROUP:
            where[g] = i = len(out)
            out.append([])
        out[i].append(it)
    return out


def _has_suspect(groups, suspects):
    return bool(suspects) and any(k in suspects for g in groups for k, _ in g)


def _run_local(todo, run_fn, base, workers, mp_context, handle, executor=None, claim=None, group=None):
    """A process pool fed a window of 2 x workers jobs; a dead worker process costs its
    in-flight tasks one attempt each (recorded as errors after _MAX_WORKER_DEATHS). Those tasks
    then run again one at a time, each alone in the pool, so that a task that kills its worker is
    charged for its own deaths only and the others are not lost with it again.
    With ``executor`` (see :func:`local_pool`) that pool is used and left running, until it breaks.
    ``claim(batch) -> items``: called on each batch before it is submitted; only the items it
    returns are run (the store's claims: another writer may be computing the others).
    ``group(task) -> hashable or None``: tasks of one value are one job, run one after the other by
    one worker (:func:`_groups`), so that what a worker keeps between runs (the envelope's shared
    prefixes) serves all of them; their records arrive together when the job ends."""
    if executor is not None and getattr(executor, "_broken", False):
        executor = None                       # a shared pool that lost a worker earlier: start afresh
    pending = deque(_groups(todo, group))
    ready = deque()                           # groups claimed by this writer, not yet submitted
    deaths = Counter()
    # the keys in flight when a worker died: each runs alone until it ends, so that a death
    # in flight is the one run's and its pool mates are not charged for it again
    suspects = set()
    window = 2 * (executor._max_workers if executor is not None else workers)
    while pending or ready:
        if executor is not None:
            pool, executor = executor, None
            shared = True
        else:
            pool = local_pool(workers, mp_context)
            shared = False
        inflight = {}
        try:
            broken = False
            while (pending or ready or inflight) and not broken:
                while (pending or ready) and len(inflight) < window:
                    if _has_suspect(inflight.values(), suspects):
                        break               # a suspect runs alone
                    if not ready:           # claim a window's worth at once: one transaction, not one per run
                        batch = [pending.popleft() for _ in range(min(len(pending), window))]
                        if claim is not None:
                            mine = {k for k, _ in claim([it for g in batch for it in g])}
                            batch = [[it for it in g if it[0] in mine] for g in batch]
                        ready.extend(g for g in batch if g)
                        continue
                    if inflight and _has_suspect([ready[0]], suspects):
                        break               # it waits until the pool is empty
                    g = ready.popleft()
                    try:
                        inflight[pool.submit(_execute_group, [t for _, t in g], run_fn, base)] = g
                    except BrokenProcessPool:       # a worker died since the last wait: not run, no death
                        ready.appendleft(g)
                        broken = True
                        break
                    except RuntimeError:
                        if not shared:
                            raise
                        ready.appendleft(g)         # its owner shut the shared pool down: start our own
                        broken = True
                        break
                if broken:
                    break
                if not inflight:
                    break
                # a shared pool's owner may shut it down with cancel_futures: a job cancelled so never
                # counts as done for cf.wait, so look for cancelled jobs every second
                done, _ = cf.wait(inflight, timeout=_CANCEL_POLL_S if shared else None,
                                  return_when=cf.FIRST_COMPLETED)
                if shared:
                    done = done | {f for f in inflight if f.cancelled()}
                back = []                                  # cancelled jobs, in submission order
                for fut in [f for f in inflight if f in done]:
                    g = inflight[fut]
                    try:
                        recs = _job_records(fut, g, BrokenProcessPool)
                    except BrokenProcessPool:
                        broken = True
                        continue
                    del inflight[fut]
                    if recs is None:
                        # cancelled: the owner of a shared pool shut it down with cancel_futures;
                        # not run, no death: run it again on a pool of our own
                        back.append(g)
                        broken = True
                        continue
                    suspects.difference_update(k for k, _ in g)
                    _hand_over(g, recs, handle)
                ready.extendleft(reversed(back))
            if broken:
                back = []                           # to run again, in submission order
                for fut, g in list(inflight.items()):
                    if fut.cancelled():
                        back.append(g)              # not run (a shared pool shut down): no death
                        continue
                    try:
                        recs = fut.result(timeout=0) if fut.done() else None
                    except Exception:
                        recs = None
                    if recs is not None:
                        suspects.difference_update(k for k, _ in g)
                        _hand_over(g, recs, handle)
                        continue
                    again = []
                    for k, t in g:
                        deaths[k] += 1
                        suspects.add(k)
                        if deaths[k] >= _MAX_WORKER_DEATHS:
                            handle(k, t, _error_record(RuntimeError(
                                f"a worker process died {deaths[k]} times while this run was in flight"),
                                error_type="WorkerDied"))
                        else:
                            again.append((k, t))
                    # still ours (no new claim needed); alone now, so that one run that kills its
                    # worker does not take the rest of its group with it again
                    back += [[it] for it in again]
                ready.extendleft(reversed(back))
                inflight.clear()
        except BaseException as exc:
            if not shared:
                if isinstance(exc, KeyboardInterrupt):
                    _terminate_workers(pool)
                pool.shutdown(wait=False, cancel_futures=True)
            raise
        if not shared or broken:
            pool.shutdown(wait=not broken)


_ADDR_RE = re.compile(r"^(?:(tcp|tls|ws|wss|ucx|inproc)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+)(?::(\d{1,5}))?$")
SCHEDULER_TIMEOUT_S = 10.0         # connecting to a --scheduler: an unreachable one fails after this


def check_scheduler_address(addr):
    """A Dask scheduler address ``[tcp://]host[:port]``, or ConfigError naming ``scheduler``."""
    if not isinstance(addr, str) or not addr.strip():
        raise ConfigError("scheduler", f"must be an address like tcp://host:8786, got {addr!r:.80}")
    m = _ADDR_RE.match(addr.strip())
    if not m or (m.group(3) is not None and not 0 < int(m.group(3)) < 65536):
        raise ConfigError("scheduler", f"must be an address like tcp://host:8786 (scheme tcp, tls, ws, wss, "
                                       f"ucx or inproc; port 1-65535), got {addr!r:.80}")
    return addr.strip()


def _distributed():
    try:
        import distributed
    except ImportError:
        raise ConfigError("scheduler", "running on Dask needs dask[distributed], which is not installed "
                                       "(pip install 'hybrid-docking[cluster]')") from None
    return distributed


def dask_client(scheduler=None, dask_local=None):
    """``(client, owned)``: a connected ``distributed.Client`` for a scheduler address, a Client
    given, or a new LocalCluster of ``dask_local`` workers; ``owned`` the objects to close.
    A malformed or unreachable address, or Dask not installed, raises ConfigError."""
    if scheduler is not None and not isinstance(scheduler, str):
        return scheduler, []                               # a Client (or look-alike) of the caller
    if scheduler is not None:
        scheduler = check_scheduler_address(scheduler)
    distributed = _distributed()
    own = []
    if scheduler is not None:
        try:
            client = distributed.Client(scheduler, timeout=SCHEDULER_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            raise ConfigError("scheduler", f"cannot connect to the Dask scheduler at {scheduler} within "
                                           f"{SCHEDULER_TIMEOUT_S:g} s: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
                              ) from None
        return client, [client]
    cluster = distributed.LocalCluster(n_workers=dask_local, threads_per_worker=1, processes=True,
                                       dashboard_address=":0")
    own.append(cluster)
    own.append(distributed.Client(cluster))
    return own[-1], own


def _run_dask(todo, run_fn, base, scheduler, dask_local, handle, bar, group=None):
    """Every job (a point, or with ``group`` a group of points, :func:`_groups`) one Dask future."""
    client, own = dask_client(scheduler, dask_local)
    from distributed import as_completed
    try:
        if getattr(client, "dashboard_link", None):
            line = f"Dask dashboard: {client.dashboard_link}"
            if bar is not None:
                bar.write(line)
            elif own:                           # a cluster of ours, no bar (progress off): where to watch it
                print(line, file=sys.stderr)
        tag = uuid.uuid4().hex[:8]
        jobs = _groups(todo, group)
        futs = client.map(_execute_group, [[t for _, t in g] for g in jobs], run_fn=run_fn, base=base, pure=False,
                          key=[f"docking-run-{g[0][0][:16]}-{len(g)}-{tag}" for g in jobs])
        by_key = {f.key: g for f, g in zip(futs, jobs)}
        try:
            for fut in as_completed(futs):
                g = by_key.pop(fut.key)
                recs = _job_records(fut, g)
                if recs is None:                           # pragma: no cover (cancelled)
                    continue
                fut.release()
                _hand_over(g, recs, handle)
        except BaseException:
            client.cancel([f for f in futs if f.key in by_key])
            raise
    finally:
        for obj in reversed(own):
            obj.close()
