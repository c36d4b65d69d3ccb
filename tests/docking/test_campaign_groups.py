"""run_tasks(group=): the points of one group run in one worker, one after the other."""

from collections import Counter, defaultdict

import pytest

from docking.campaign import load_results, run_tasks
from docking.campaign.executors import MAX_GROUP, _groups, _hand_over, _job_records
from tests.docking.campaign_fakes import LOG_ENV, dying_run, fake_run, logged_calls


def test_groups_keep_first_seen_order_cut_long_groups_and_leave_none_alone():
    items = [(i, {"g": g}) for i, g in enumerate("aabNaNcb")]
    got = _groups(items, lambda t: None if t["g"] == "N" else t["g"])
    assert [[k for k, _ in g] for g in got] == [[0, 1, 4], [2, 7], [3], [5], [6]]
    assert [[k for k, _ in g] for g in _groups(items, None)] == [[i] for i in range(8)]
    many = [(i, {}) for i in range(2 * MAX_GROUP + 1)]
    assert [len(g) for g in _groups(many, lambda t: 0)] == [MAX_GROUP, MAX_GROUP, 1]


def test_job_records_reach_the_handler_in_order_and_a_failed_job_gives_each_item_its_error():
    import concurrent.futures as cf
    from concurrent.futures.process import BrokenProcessPool
    job = [("k1", {"a": 1}), ("k2", {"a": 2})]
    got = []

    def handle(k, t, rec):
        got.append((k, t, rec))

    done = cf.Future()
    done.set_result([{"status": "ok"}, {"status": "failed"}])
    _hand_over(job, _job_records(done, job), handle)
    assert got == [("k1", {"a": 1}, {"status": "ok"}), ("k2", {"a": 2}, {"status": "failed"})]
    failed = cf.Future()
    failed.set_exception(TypeError("cannot pickle"))
    recs = _job_records(failed, job)
    assert len(recs) == 2 and all(r["status"] == "error" and r["error_type"] == "TypeError"
                                  and r["error"] == "cannot pickle" for r in recs)
    broken = cf.Future()
    broken.set_exception(BrokenProcessPool("a worker died"))
    assert _job_records(broken, job)[0]["status"] == "error"          # Dask: an error like any other
    with pytest.raises(BrokenProcessPool):                             # the local pool: run it again
        _job_records(broken, job, BrokenProcessPool)
    cancelled = cf.Future()
    cancelled.cancel()
    assert _job_records(cancelled, job) is None


def test_a_group_runs_in_one_worker_and_every_record_is_stored(tmp_path, monkeypatch):
    log = tmp_path / "calls.log"
    monkeypatch.setenv(LOG_ENV, str(log))
    tasks = [{"wind.speed": float(v), "unberthing.method": m} for v in range(6) for m in ("UNB1", "UNB2")]
    db = tmp_path / "g.db"
    summ = run_tasks(tasks, db, base="s2_unb2_sw1", run_fn=fake_run, workers=2, progress=False,
                     group=lambda t: t["wind.speed"])
    assert summ.done == len(tasks) and summ.errored == 0
    pids = defaultdict(set)
    for pid, ov in logged_calls(log, with_pid=True):
        pids[ov["wind.speed"]].add(pid)
    assert len(pids) == 6 and all(len(p) == 1 for p in pids.values())
    # the records are those of ungrouped runs
    db2 = tmp_path / "u.db"
    run_tasks(tasks, db2, base="s2_unb2_sw1", run_fn=fake_run, workers=2, progress=False)
    a = {r["key"]: (r["status"], r["result"]["metrics"]) for r in load_results(db, full=True)}
    b = {r["key"]: (r["status"], r["result"]["metrics"]) for r in load_results(db2, full=True)}
    assert a == b and len(a) == len(tasks)


def test_a_run_that_kills_its_worker_costs_its_group_one_attempt_only(tmp_path, monkeypatch):
    log = tmp_path / "calls.log"
    monkeypatch.setenv(LOG_ENV, str(log))
    tasks = [{"wind.speed": 1.0, "unberthing.method": m, "fake.die": m == "UNB2"} for m in ("UNB1", "UNB2", "X")]
    db = tmp_path / "d.db"
    summ = run_tasks(tasks, db, base="s2_unb2_sw1", run_fn=dying_run, workers=1, progress=False,
                     group=lambda t: t["wind.speed"], validate=False)
    rows = {r["params"]["unberthing.method"]: r for r in load_results(db, full=True)}
    assert summ.done == 3
    assert rows["UNB1"]["status"] == "ok" and rows["X"]["status"] == "ok"
    assert rows["UNB2"]["status"] == "error" and rows["UNB2"]["error_type"] == "WorkerDied"
    calls = [ov["unberthing.method"] for ov in logged_calls(log)]
    # the killer ran 3 times (_MAX_WORKER_DEATHS); its group mates, alone after the first death, are done
    assert calls.count("UNB2") == 3
    assert calls.count("UNB1") == 2 and calls.count("X") == 1    # X never started in the grouped job


@pytest.mark.parametrize("workers", [1, 2])
@pytest.mark.parametrize("killer", ["first", "last"])
def test_after_a_worker_death_the_runs_in_flight_run_alone_so_only_the_killer_is_charged(
        tmp_path, monkeypatch, workers, killer):
    # the killer first: submitted first again after each death, it took the runs queued behind it
    # down with it until they too reached _MAX_WORKER_DEATHS (a CI failure)
    log = tmp_path / "calls.log"
    monkeypatch.setenv(LOG_ENV, str(log))
    speeds = [0.4 * v for v in range(7)]                 # all below the fake's failing 3 m/s
    if killer == "last":
        speeds = speeds[1:] + speeds[:1]
    tasks = [{"wind.speed": v, "fake.die": v == 0} for v in speeds]
    db = tmp_path / "k.db"
    summ = run_tasks(tasks, db, base="s2_unb2_sw1", run_fn=dying_run, workers=workers, progress=False,
                     validate=False)
    rows = {r["params"]["wind.speed"]: r for r in load_results(db, full=True)}
    assert summ.done == len(tasks) and summ.errored == 1
    assert rows[0.0]["error_type"] == "WorkerDied"
    assert all(rows[v]["status"] == "ok" for v in speeds if v)
    calls = Counter(ov["wind.speed"] for ov in logged_calls(log))
    assert calls[0.0] == 3
    assert all(calls[v] <= 2 for v in speeds if v), calls


def test_the_envelope_groups_the_methods_of_one_wind_point(tmp_path, monkeypatch):
    import docking.campaign as campaign
    from docking.envelope import envelope

    seen = {}

    class Stop(Exception):
        pass

    def spy(tasks, db, **kw):
        seen["tasks"], seen["group"] = list(tasks), kw.get("group")
        raise Stop

    monkeypatch.setattr(campaign, "run_tasks", spy)
    with pytest.raises(Stop):
        envelope("s2_unb1_reset05", [0, 90], "UNB1:0.5,UNB2:SW1:ff", db=tmp_path / "e.db", workers=0,
                 quasi=False)
    g, tasks = seen["group"], seen["tasks"]
    assert g is not None
    by_wind = defaultdict(set)
    for t in tasks:
        by_wind[(t["wind.speed"], t["wind.direction_from"])].add(g(t))
    # one group per wind point (both methods in it), and different wind points in different groups
    assert all(len(v) == 1 for v in by_wind.values())
    assert len({next(iter(v)) for v in by_wind.values()}) == len(by_wind) == 3    # 0 m/s once, 6 m/s twice
    # a run function of the caller's: no grouping (the default run function's caches are what it is for)
    with pytest.raises(Stop):
        envelope("s2_unb1_reset05", [0], "UNB1:0.5", db=tmp_path / "f.db", workers=0, quasi=False, run_fn=fake_run)
    assert seen["group"] is None


def test_a_group_is_one_dask_job(tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    log = tmp_path / "calls.log"
    monkeypatch.setenv(LOG_ENV, str(log))
    tasks = [{"wind.speed": float(v), "unberthing.method": m} for v in range(4) for m in ("UNB1", "UNB2", "X")]
    summ = run_tasks(tasks, tmp_path / "k.db", base="s2_unb2_sw1", run_fn=fake_run, dask_local=2, progress=False,
                     group=lambda t: t["wind.speed"], validate=False)
    assert summ.done == len(tasks) and summ.errored == 0
    pids = defaultdict(set)
    for pid, ov in logged_calls(log, with_pid=True):
        pids[ov["wind.speed"]].add(pid)
    assert sorted(pids) == [0.0, 1.0, 2.0, 3.0] and all(len(p) == 1 for p in pids.values())
    assert len(load_results(tmp_path / "k.db")) == len(tasks)


def test_jobs_cancelled_by_a_shared_pools_owner_run_on_a_pool_of_our_own():
    # the owner of a shared executor shuts it down with cancel_futures while jobs are queued: each
    # cancelled job is run again on a pool of _run_local's own, once (before, a cancelled future
    # stayed in flight and cf.wait returned it forever)
    import concurrent.futures as cf
    import threading

    from docking.campaign.executors import _run_local
    pool = cf.ThreadPoolExecutor(1)
    pool.submit(int).result()
    pool._max_workers = 3                    # a window of 6 jobs on one thread: 5 wait in its queue
    got = []

    def handle(k, t, rec):
        got.append(k)
        if len(got) == 1:
            pool.shutdown(wait=False, cancel_futures=True)
    todo = [(f"k{i}", {"fake.sleep": 0.2, "i": i}) for i in range(4)]
    th = threading.Thread(target=_run_local, args=(todo, fake_run, "s2_unb2_sw1", 1, "spawn", handle),
                          kwargs=dict(executor=pool), daemon=True)
    th.start()
    th.join(60.0)
    assert not th.is_alive()
    assert sorted(got) == ["k0", "k1", "k2", "k3"]          # each once
