"""Tests of docking.campaign: axes, TOML, keys, the SQLite store, resume, kill, Dask."""

import json
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from docking.campaign import (
    Axis,
    Campaign,
    load_results,
    run_campaign,
    run_key,
    run_tasks,
    to_pandas,
)
from docking.errors import ConfigError
from tests.docking import campaign_fakes as fakes
from tests.docking.campaign_fakes import LOG_ENV, fake_run, logged_calls, numeric_run, raising_run, sleepy_run

ROOT = Path(__file__).resolve().parents[2]
BASE = "s2_unb2_sw1_ff"


def small_campaign(**kw):
    return Campaign(base=BASE, axes=[Axis.grid("wind.speed", [1.0, 2.0, 3.0]),
                                     Axis.grid("wind.direction_from", [0, 90, 180, 270])],
                    fixed={"sim.t_end": 400.0}, name="small", **kw)


def _essence(rows):
    """What must not depend on where a run ran: params -> (status, success, metrics)."""
    return {json.dumps(r["params"], sort_keys=True): (r["status"], r["success"], r["metrics"]) for r in rows}


@pytest.fixture
def call_log(tmp_path, monkeypatch):
    path = tmp_path / "calls.log"
    monkeypatch.setenv(LOG_ENV, str(path))     # inherited by spawned worker processes
    return path


# ------------------------------------------------------------------------------------------
class TestAxis:
    def test_grid_keeps_values_and_order(self):
        a = Axis.grid("wind.direction_from", range(0, 360, 90))
        assert a.values == [0, 90, 180, 270] and len(a) == 4

    def test_linspace_includes_both_ends(self):
        assert Axis.linspace("wind.speed", 0.5, 4.0, 8).values[0] == 0.5
        assert Axis.linspace("wind.speed", 0.5, 4.0, 8).values[-1] == 4.0
        assert len(Axis.linspace("wind.speed", 0.5, 4.0, 8)) == 8

    def test_numpy_values_become_python(self):
        np = pytest.importorskip("numpy")
        a = Axis.grid("wind.speed", np.array([1.0, 2.5]))
        assert a.values == [1.0, 2.5] and all(type(v) is float for v in a.values)

    def test_random_integers_reproducible_in_bounds(self):
        a = Axis.random("wind.seed", n=200, seed=1, integers=(0, 9))
        assert a.values == Axis.random("wind.seed", n=200, seed=1, integers=(0, 9)).values
        assert set(a.values) == set(range(10))                      # both ends reached
        assert all(type(v) is int for v in a.values)
        assert a.values != Axis.random("wind.seed", n=200, seed=2, integers=(0, 9)).values

    def test_random_samples_are_fixed_numbers(self):
        # a pure function of (seed, key, index): the same on every machine and numpy version
        assert Axis.random("wind.seed", n=3, seed=1, integers=(0, 10**6)).values == [188223, 668479, 808457]

    def test_uniform_reproducible_prefix_and_in_range(self):
        a = Axis.uniform("wind.speed", 0.5, 4.0, n=50, seed=2)
        b = Axis.uniform("wind.speed", 0.5, 4.0, n=80, seed=2)
        assert b.values[:50] == a.values                            # growing n keeps the runs done
        assert all(0.5 <= v < 4.0 for v in b.values)
        assert len(set(b.values)) == 80
        # different keys with the same seed are not the same stream
        c = Axis.uniform("wind.direction_from", 0.5, 4.0, n=50, seed=2)
        assert c.values != a.values

    def test_choices(self):
        a = Axis.random("unberthing.method", n=40, seed=3, choices=["UNB1", "UNB2"])
        assert set(a.values) == {"UNB1", "UNB2"}

    @pytest.mark.parametrize("make, key", [
        (lambda: Axis.grid("wind..speed", [1.0]), "wind..speed"),
        (lambda: Axis.grid("wind speed", [1.0]), "wind speed"),
        (lambda: Axis.grid("wind.speed", []), "wind.speed"),
        (lambda: Axis.grid("wind.speed", [1.0, float("nan")]), "wind.speed"),
        (lambda: Axis.grid("wind.speed", [None]), "wind.speed"),
        (lambda: Axis.grid("wind.speed", 3.0), "wind.speed"),
        (lambda: Axis.uniform("wind.speed", 4.0, 1.0, n=5, seed=1), "wind.speed"),
        (lambda: Axis.uniform("wind.speed", 1.0, 4.0, n=0, seed=1), "wind.speed"),
        (lambda: Axis.uniform("wind.speed", 1.0, 4.0, n=5, seed=-1), "wind.speed"),
        (lambda: Axis.random("wind.seed", n=5, seed=1, integers=(0.5, 3)), "wind.seed"),
        (lambda: Axis.random("wind.seed", n=5, seed=1), "wind.seed"),
        (lambda: Axis.random("wind.seed", n=5, seed=1, integers=(0, 3), choices=[1]), "wind.seed"),
    ])
    def test_bad_axis_raises_config_error_naming_the_key(self, make, key):
        with pytest.raises(ConfigError) as exc:
            make()
        assert exc.value.field == key and key in str(exc.value)


class TestCampaign:
    def test_product_order_and_fixed(self):
        c = small_campaign()
        tasks = c.tasks()
        assert len(c) == len(tasks) == 12
        assert tasks[0] == {"sim.t_end": 400.0, "wind.speed": 1.0, "wind.direction_from": 0}
        assert tasks[1]["wind.direction_from"] == 90 and tasks[4]["wind.speed"] == 2.0  # first axis slowest
        assert len({json.dumps(t, sort_keys=True) for t in tasks}) == 12

    def test_group_zips_axes(self):
        c = Campaign(base=BASE, axes=[
            Axis.uniform("wind.speed", 0.5, 4.0, n=10, seed=1, group="mc"),
            Axis.grid("unberthing.method", ["UNB1", "UNB2"]),
            Axis.uniform("wind.direction_from", 0.0, 360.0, n=10, seed=2, group="mc")])
        tasks = c.tasks()
        assert len(c) == len(tasks) == 20
        speeds = Axis.uniform("wind.speed", 0.5, 4.0, n=10, seed=1).values
        dirs = Axis.uniform("wind.direction_from", 0.0, 360.0, n=10, seed=2).values
        assert [(t["wind.speed"], t["wind.direction_from"]) for t in tasks[::2]] == list(zip(speeds, dirs))
        assert [t["unberthing.method"] for t in tasks[:2]] == ["UNB1", "UNB2"]

    def test_group_length_mismatch(self):
        with pytest.raises(ConfigError, match="wind.speed"):
            Campaign(base=BASE, axes=[Axis.uniform("wind.speed", 0.5, 4.0, n=10, seed=1, group="g"),
                                      Axis.uniform("wind.direction_from", 0, 360, n=9, seed=1, group="g")])

    def test_duplicate_and_conflicting_keys(self):
        with pytest.raises(ConfigError, match="wind.speed"):
            Campaign(base=BASE, axes=[Axis.grid("wind.speed", [1])], fixed={"wind.speed": 2})
        with pytest.raises(ConfigError, match="wind.speed"):
            Campaign(base=BASE, axes=[Axis.grid("wind.speed", [1]), Axis.grid("wind.speed", [2])])
        with pytest.raises(ConfigError, match="wind"):
            Campaign(base=BASE, fixed={"wind": 1, "wind.speed": 2})
        with pytest.raises(ConfigError) as exc:
            Campaign(base=BASE, fixed={"sim.t-end": 1.0})
        assert exc.value.field == "sim.t-end"

    def test_nested_fixed_is_flattened(self):
        assert Campaign(base=BASE, fixed={"sim": {"t_end": 300.0}}).fixed == {"sim.t_end": 300.0}

    def test_toml_round_trip(self, tmp_path):
        c = Campaign(base=BASE, name="rose", description="wind rose \"quoted\" ünïcode", axes=[
            Axis.grid("wind.speed", [0.1, 1 / 3, 2.0]),
            Axis.grid("unberthing.method", ["UNB1", "UNB2"]),
            Axis.grid("unberthing.wind_feedforward", [True, False]),
            Axis.grid("quay.beta", [[0.0, 90.0], [0.0, 45.0]]),
            Axis.random("wind.seed", n=5, seed=7, integers=(0, 10**6), group="mc"),
            Axis.uniform("wind.direction_from", 0.0, 360.0, n=5, seed=8, group="mc"),
            Axis.random("unberthing.switch", n=3, seed=1, choices=["SW1", "SW2"])],
            fixed={"sim.t_end": 400.0, "unberthing.reset_distance": "none", "mission.quay_time": 50})
        path = tmp_path / "c.toml"
        c.to_toml(path)
        back = Campaign.from_toml(path)
        assert back == c
        assert back.tasks() == c.tasks()

    def test_hand_written_toml(self, tmp_path):
        (tmp_path / "my_base.toml").write_text('name = "mine"\n')
        (tmp_path / "c.toml").write_text(textwrap.dedent("""
            [campaign]
            name = "by hand"
            base = "my_base.toml"          # relative to this file

            [fixed]
            sim.t_end = 300.0
            [fixed.unberthing]
            method = "UNB2"

            [[axis]]
            key = "wind.direction_from"
            range = [0, 360, 45]

            [[axis]]
            key = "wind.speed"
            linspace = [1.0, 3.0, 3]

            [[axis]]
            key = "wind.seed"
            random = { integers = [0, 1000], n = 2, seed = 5 }
        """))
        c = Campaign.from_toml(tmp_path / "c.toml")
        assert c.base == str((tmp_path / "my_base.toml").resolve())
        assert c.fixed == {"sim.t_end": 300.0, "unberthing.method": "UNB2"}
        assert len(c) == 8 * 3 * 2
        assert c.axes[0].values == list(range(0, 360, 45))

    @pytest.mark.parametrize("axis, field", [
        ('key = "wind.speed"\nvales = [1.0]', "axis[0].vales"),
        ('values = [1.0]', "axis[0].key"),
        ('key = "wind.speed"', "wind.speed"),
        ('key = "wind.speed"\nvalues = []', "wind.speed"),
        ('key = "wind.speed"\nrandom = { uniform = [1, 2], n = 3 }', "wind.speed"),
        ('key = "wind.speed"\nrandom = { uniform = [1, 2], n = 3, seed = 1, sead = 2 }', "wind.speed"),
        ('key = "wind.sp eed"\nvalues = [1]', "wind.sp eed"),
        ('key = "wind.direction_from"\nrange = [0, 360, 0]', "wind.direction_from"),
        ('key = 5\nvalues = [1]', "axis[0].key"),
    ])
    def test_bad_toml_names_the_key(self, tmp_path, axis, field):
        p = tmp_path / "bad.toml"
        p.write_text(f'[campaign]\nbase = "{BASE}"\n\n[[axis]]\n{axis}\n')
        with pytest.raises(ConfigError) as exc:
            Campaign.from_toml(p)
        assert exc.value.field == field

    def test_toml_unknown_campaign_field_and_missing_base(self, tmp_path):
        p = tmp_path / "bad.toml"
        p.write_text(f'[campaign]\nbase = "{BASE}"\nworkers = 3\n')
        with pytest.raises(ConfigError, match="campaign.workers"):
            Campaign.from_toml(p)
        p.write_text('[campaign]\nname = "x"\n')
        with pytest.raises(ConfigError, match="campaign.base"):
            Campaign.from_toml(p)


class TestRunKey:
    def test_stable_and_canonical(self):
        k = run_key("some_scenario_name", {"wind.speed": 2.0, "wind.seed": 3})
        assert k == run_key("some_scenario_name", {"wind.seed": 3, "wind.speed": 2})   # order, 2 == 2.0
        assert k == "2b81afb8a712f3bc56566d1beb8924b4"          # pinned: same on every machine/run
        assert k != run_key("other_scenario", {"wind.speed": 2.0, "wind.seed": 3})
        assert k != run_key("some_scenario_name", {"wind.speed": 2.5, "wind.seed": 3})

    def test_file_base_hashes_content(self, tmp_path):
        p = tmp_path / "b.toml"
        p.write_text("a = 1\n")
        k1 = run_key(str(p), {"wind.speed": 1.0})
        p.write_text("a = 2\n")
        assert run_key(str(p), {"wind.speed": 1.0}) != k1


# ------------------------------------------------------------------------------------------
class TestRunLocal:
    def test_rows_written_and_loaded(self, tmp_path):
        db = tmp_path / "r.db"
        s = run_campaign(small_campaign(), db, workers=2, run_fn=fake_run, progress=False)
        assert (s.total, s.skipped, s.done, s.succeeded, s.failed, s.errored) == (12, 0, 12, 8, 4, 0)
        rows = load_results(db)
        assert len(rows) == 12
        r = next(r for r in rows if r["params"]["wind.speed"] == 3.0)
        assert r["status"] == "failed" and r["success"] is False and r["failure"] == "max_bounce"
        assert r["termination"] == "T_END" and r["jumps"] == 1
        expected = fake_run(BASE, r["params"])["metrics"]
        assert r["metrics"] == expected
        assert r["key"] == run_key(BASE, r["params"]) and r["campaign"] == "small"
        assert r["wall_time_s"] >= 0
        # one column per metric, queryable in plain SQL
        with sqlite3.connect(db) as con:
            assert con.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
            n = con.execute("SELECT count(*) FROM runs WHERE metric_clear_time > 30").fetchone()[0]
            spec = con.execute("SELECT spec FROM campaigns WHERE name = 'small'").fetchone()[0]
        assert n == 4                               # wind.speed 3: 20 + 5*3 = 35 s
        assert Campaign.from_dict(__import__("tomllib").loads(spec)) == small_campaign()
        flat = load_results(db, flat=True)
        assert flat[0]["wind.speed"] in (1.0, 2.0, 3.0) and "clear_time" in flat[0]
        full = load_results(db, keys=s.keys[:2], full=True)
        assert [r["key"] for r in full] == s.keys[:2] and full[0]["result"]["modes"][0] == {"sup": 1, "t": 0.0}

    def test_serial_equals_processes(self, tmp_path):
        a = run_campaign(small_campaign(), tmp_path / "a.db", workers=0, run_fn=fake_run, progress=False)
        b = run_campaign(small_campaign(), tmp_path / "b.db", workers=2, run_fn=fake_run, progress=False)
        assert a.keys == b.keys
        assert _essence(load_results(tmp_path / "a.db")) == _essence(load_results(tmp_path / "b.db"))

    def test_raising_run_is_recorded_and_campaign_completes(self, tmp_path):
        c = Campaign(base=BASE, axes=[Axis.grid("wind.speed", [0.0, 1.0, 2.0, 2.5, 3.5])])
        s = run_campaign(c, tmp_path / "e.db", workers=2, run_fn=raising_run, progress=False)
        assert (s.done, s.errored, s.succeeded, s.failed) == (5, 2, 2, 1)
        rows = {r["params"]["wind.speed"]: r for r in load_results(tmp_path / "e.db")}
        assert len(rows) == 5
        e = rows[2.0]
        assert e["status"] == "error" and e["success"] is None
        assert e["error_type"] == "ValueError" and e["error"] == "bad wind speed 2.0"
        assert "raising_run" in e["traceback"] and e["metrics"] == {}
        assert rows[0.0]["error_type"] == "ZeroDivisionError"
        errs = load_results(tmp_path / "e.db", status="error")
        assert {r["key"] for r in errs} == {rows[0.0]["key"], rows[2.0]["key"]}

    def test_numerical_failure_recorded_with_cause(self, tmp_path):
        c = Campaign(base=BASE, axes=[Axis.grid("wind.speed", [1.0, 6.0])])
        run_campaign(c, tmp_path / "n.db", workers=0, run_fn=numeric_run, progress=False)
        r = next(r for r in load_results(tmp_path / "n.db") if r["params"]["wind.speed"] == 6.0)
        assert r["status"] == "failed" and r["termination"] == "BLOWUP" and r["failure"].startswith("BLOWUP")
        assert r["metrics"]["impact_speed"] is None                 # NaN stored as null (valid JSON)

    def test_resume_skips_finished_runs(self, tmp_path, call_log):
        db = tmp_path / "r.db"
        c = small_campaign()
        first = run_tasks(c.tasks()[:5], db, base=c.base, run_fn=fake_run, workers=2, progress=False)
        assert first.done == 5
        s = run_campaign(c, db, workers=2, run_fn=fake_run, progress=False)
        assert (s.total, s.skipped, s.done) == (12, 5, 7)
        calls = logged_calls(call_log)
        assert len(calls) == 12                                     # 5 + 7: nothing ran twice
        again = run_campaign(c, db, workers=2, run_fn=fake_run, progress=False)
        assert (again.skipped, again.done) == (12, 0) and len(logged_calls(call_log)) == 12
        assert len(load_results(db)) == 12

    def test_retry_errors(self, tmp_path, call_log):
        c = Campaign(base=BASE, axes=[Axis.grid("wind.speed", [1.0, 2.0])])
        db = tmp_path / "r.db"
        run_campaign(c, db, workers=0, run_fn=raising_run, progress=False)
        assert run_campaign(c, db, workers=0, run_fn=fake_run, progress=False).done == 0   # errors are done
        s = run_campaign(c, db, workers=0, run_fn=fake_run, progress=False, retry_errors=True)
        assert (s.skipped, s.done, s.succeeded) == (1, 1, 1)
        rows = load_results(db)
        assert len(rows) == 2 and all(r["status"] == "ok" and r["error"] is None for r in rows)

    def test_duplicate_points_run_once(self, tmp_path, call_log):
        tasks = [{"wind.speed": 1.0}, {"wind.speed": 1}, {"wind.speed": 2.0}]
        s = run_tasks(tasks, tmp_path / "d.db", base=BASE, run_fn=fake_run, workers=0, progress=False)
        assert (s.total, s.duplicates, s.done) == (2, 1, 2) and s.keys[0] == s.keys[1]
        assert len(logged_calls(call_log)) == 2

    def test_validate_hook_fails_before_any_run(self, tmp_path, call_log):
        def validate(base, overrides):
            if "wind.sped" in overrides:
                raise ConfigError("wind.sped", "unknown scenario key")
        with pytest.raises(ConfigError, match="wind.sped"):
            run_tasks([{"wind.speed": 1.0}, {"wind.sped": 1.0}], tmp_path / "v.db", base=BASE,
                      run_fn=fake_run, workers=0, validate=validate, progress=False)
        assert logged_calls(call_log) == []

    def test_unpicklable_run_fn_is_a_clear_error(self, tmp_path):
        with pytest.raises(TypeError, match="top-level function"):
            run_tasks([{"wind.speed": 1.0}], tmp_path / "p.db", base=BASE, run_fn=lambda s, o: {},
                      workers=2, progress=False)

    def test_progress_bar(self, tmp_path, capsys):
        run_campaign(small_campaign(), tmp_path / "p.db", workers=0, run_fn=fake_run, progress=True)
        err = capsys.readouterr().err
        assert "12/12" in err and "ok=8" in err and "failed=4" in err
        run_campaign(small_campaign(), tmp_path / "p.db", workers=0, run_fn=fake_run, progress=True)
        assert "12 runs already in the database" in capsys.readouterr().err

    def test_to_pandas(self, tmp_path):
        run_campaign(small_campaign(), tmp_path / "p.db", workers=0, run_fn=fake_run, progress=False)
        try:
            import pandas  # noqa: F401
        except ImportError:
            with pytest.raises(ImportError, match="pandas"):
                to_pandas(tmp_path / "p.db")
        else:
            df = to_pandas(tmp_path / "p.db")
            assert len(df) == 12 and "wind.speed" in df.columns and "clear_time" in df.columns

    def test_missing_db_is_not_created_by_load(self, tmp_path):
        with pytest.raises(FileNotFoundError):
            load_results(tmp_path / "nope.db")
        assert not (tmp_path / "nope.db").exists()


class TestRealRunFunction:
    """docking.api.run_json, the default run function (skipped until it exists)."""

    def test_default_validation_names_a_misspelt_key_before_any_run(self, tmp_path):
        pytest.importorskip("docking.api")
        c = Campaign(base=BASE, axes=[Axis.grid("wind.sped", [1.0, 2.0])])
        with pytest.raises(ConfigError) as exc:
            run_campaign(c, tmp_path / "v.db", workers=0, progress=False)
        assert exc.value.field == "wind.sped"
        assert load_results(tmp_path / "v.db") == []

    def test_two_real_runs(self, tmp_path):
        pytest.importorskip("docking.api")
        c = Campaign(base=BASE, axes=[Axis.grid("wind.speed", [1.0, 2.7])], fixed={"sim.t_end": 300.0})
        s = run_campaign(c, tmp_path / "real.db", workers=0, progress=False)
        assert s.done == 2 and s.errored == 0
        rows = load_results(tmp_path / "real.db", full=True)
        for r in rows:
            assert r["status"] in ("ok", "failed") and r["termination"]
            assert r["result"]["config"]["wind"]["speed"] == r["params"]["wind.speed"]
            assert "berthing_time" in r["metrics"]


# ------------------------------------------------------------------------------------------
KILL_SCRIPT = """
import sys
sys.path.insert(0, {root!r})
from docking.campaign import Axis, Campaign, run_campaign
from tests.docking.campaign_fakes import sleepy_run
if __name__ == "__main__":
    c = Campaign(base={base!r}, axes=[Axis.grid("wind.speed", [0.25 * i for i in range(16)])],
                 fixed={{"fake.sleep": 0.15}}, name="killed")
    run_campaign(c, {db!r}, workers=2, run_fn=sleepy_run, progress=False)
"""


def _count_rows(db):
    try:
        with sqlite3.connect(db, timeout=5) as con:
            return con.execute("SELECT count(*) FROM runs").fetchone()[0]
    except sqlite3.OperationalError:          # not created yet
        return 0


def test_sigkill_mid_campaign_then_resume(tmp_path, monkeypatch):
    db = str(tmp_path / "k.db")
    monkeypatch.setenv(LOG_ENV, str(tmp_path / "first.log"))
    proc = subprocess.Popen([sys.executable, "-c", KILL_SCRIPT.format(root=str(ROOT), base=BASE, db=db)],
                            start_new_session=True, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 30
        while _count_rows(db) < 4:
            assert proc.poll() is None, proc.stderr.read().decode()
            assert time.monotonic() < deadline, "campaign did not start"
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGKILL)           # the campaign process, mid-way, no clean-up
        proc.wait(10)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)    # its worker processes too
        except ProcessLookupError:
            pass
    before = load_results(db)
    assert 4 <= len(before) < 16
    done_before = {r["params"]["wind.speed"] for r in before}
    with sqlite3.connect(db) as con:
        assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"

    monkeypatch.setenv(LOG_ENV, str(tmp_path / "second.log"))
    c = Campaign(base=BASE, axes=[Axis.grid("wind.speed", [0.25 * i for i in range(16)])],
                 fixed={"fake.sleep": 0.15}, name="killed")
    s = run_campaign(c, db, workers=2, run_fn=sleepy_run, progress=False)
    assert (s.skipped, s.done) == (len(before), 16 - len(before))
    second = {o["wind.speed"] for o in logged_calls(tmp_path / "second.log")}
    assert second == {0.25 * i for i in range(16)} - done_before    # exactly the missing ones
    after = load_results(db)
    keys = [r["key"] for r in after]
    assert len(after) == 16 and len(set(keys)) == 16                   # none lost, none twice
    assert {r["params"]["wind.speed"] for r in after} == {0.25 * i for i in range(16)}
    assert [r for r in after if r["key"] in {b["key"] for b in before}] == before   # untouched


# ------------------------------------------------------------------------------------------
distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def dask_client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                       dashboard_address=None)
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()


class TestDask:
    def test_same_rows_as_local_processes(self, tmp_path, dask_client):
        c = Campaign(base=BASE, axes=[Axis.grid("wind.speed", [0.0, 1.0, 2.0, 3.0]),
                                      Axis.random("wind.seed", n=3, seed=4, integers=(0, 99))])
        local = run_campaign(c, tmp_path / "l.db", workers=2, run_fn=raising_run, progress=False)
        dask = run_campaign(c, tmp_path / "d.db", scheduler=dask_client, run_fn=raising_run, progress=False)
        assert (local.done, local.errored) == (dask.done, dask.errored) == (12, 6)
        a, b = load_results(tmp_path / "l.db"), load_results(tmp_path / "d.db")
        assert _essence(a) == _essence(b)
        assert {r["key"] for r in a} == {r["key"] for r in b}
        def errors(rows):
            return {(r["key"], r["error_type"], r["error"]) for r in rows}
        assert errors(a) == errors(b)

    def test_resume_on_dask(self, tmp_path, dask_client, call_log):
        c = small_campaign()
        run_tasks(c.tasks()[:7], tmp_path / "r.db", base=c.base, run_fn=fake_run, scheduler=dask_client,
                  progress=False)
        s = run_campaign(c, tmp_path / "r.db", scheduler=dask_client, run_fn=fake_run, progress=False)
        assert (s.skipped, s.done) == (7, 5) and len(logged_calls(call_log)) == 12

    def test_dask_local_cluster_of_processes(self, tmp_path):
        c = small_campaign()
        s = run_campaign(c, tmp_path / "p.db", dask_local=2, run_fn=fake_run, progress=False)
        assert s.done == 12
        ref = run_campaign(c, tmp_path / "s.db", workers=0, run_fn=fake_run, progress=False)
        assert ref.keys == s.keys
        assert _essence(load_results(tmp_path / "p.db")) == _essence(load_results(tmp_path / "s.db"))
        assert len({r["worker"] for r in load_results(tmp_path / "p.db")} - {None}) >= 1

    def test_scheduler_and_dask_local_exclusive(self, tmp_path):
        with pytest.raises(ConfigError, match="scheduler"):
            run_campaign(small_campaign(), tmp_path / "x.db", scheduler="tcp://127.0.0.1:1", dask_local=2,
                         run_fn=fake_run)


def test_fakes_module_is_importable_by_name():
    assert fakes.fake_run.__module__ == "tests.docking.campaign_fakes"


def test_docs_examples_run(tmp_path, monkeypatch):
    """The python blocks of docs/campaigns.md run as written (the first needs docking.api)."""
    import re
    pytest.importorskip("docking.api")
    text = (ROOT / "docs" / "campaigns.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) >= 2
    monkeypatch.chdir(tmp_path)
    for code in blocks:
        exec(compile(code, "docs/campaigns.md", "exec"), {"__name__": "__main__"})
    assert len(load_results(tmp_path / "wind-demo.db")) == 4


def test_a_shared_pool_serves_several_calls_and_stays_up(tmp_path):
    from docking.campaign import load_results, local_pool, run_tasks
    from tests.docking.campaign_fakes import fake_run
    db = tmp_path / "shared.db"
    with local_pool(2) as pool:
        a = run_tasks([{"wind.speed": v} for v in (1.0, 2.0, 3.0)], db, base="s1_unb1_reset05",
                      run_fn=fake_run, workers=2, progress=False, validate=False, executor=pool)
        b = run_tasks([{"wind.speed": v} for v in (4.0, 5.0)], db, base="s1_unb1_reset05",
                      run_fn=fake_run, workers=2, progress=False, validate=False, executor=pool)
        assert not getattr(pool, "_broken", False)
        assert pool.submit(abs, -3).result(timeout=30) == 3          # still running after both calls
    assert a.done == 3 and b.done == 2
    rows = load_results(db)
    assert sorted(r["params"]["wind.speed"] for r in rows) == [1.0, 2.0, 3.0, 4.0, 5.0]
    assert len({r["worker"] for r in rows}) <= 2                        # the same two worker processes
