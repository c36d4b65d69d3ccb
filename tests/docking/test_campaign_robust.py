"""docking campaign / envelope under hostile input and concurrent writers (issue 11), and the
campaign report and envelope progress/units (issue 9 section 3).

Each case of issue 11's campaign list is a regression test here: exit 2 with one line naming
the file or key, never a traceback, never a file overwritten that is not our database.
"""

import json
import math
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from docking import cli
from docking.campaign import Axis, Campaign, campaign_report, load_results, run_campaign, run_tasks, to_pandas
from docking.campaign import store as store_mod
from docking.campaign.spec import DEFAULT_MAX_RUNS
from docking.errors import ConfigError
from tests.docking import campaign_fakes as fakes
from tests.docking.campaign_fakes import LOG_ENV, fake_run, logged_calls

ROOT = Path(__file__).resolve().parents[2]
BASE = "s2_unb2_sw1_ff"
GOOD = f'[campaign]\nname = "t"\nbase = "{BASE}"\n\n[[axis]]\nkey = "wind.speed"\nvalues = [0.5, 1.0, 3.5]\n'


@pytest.fixture
def fake_cli(monkeypatch):
    """``docking ...`` in this process, the default run function replaced by the fast fake
    (campaigns then need --workers 0: spawned workers would import the real one)."""
    import docking.api
    monkeypatch.setattr(docking.api, "run_json", fake_run)

    def run(argv, capsys):
        try:
            rc = cli.main(argv)
        except SystemExit as exc:          # argparse usage errors
            rc = exc.code
        out, err = capsys.readouterr()
        return rc, out, err
    return run


def assert_refused(rc, err, *needles):
    assert rc == 2, err
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("docking: error: ")
    for n in needles:
        assert n in lines[0], (n, lines[0])


def write(path, data):
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return path


# ------------------------------------------------------------------------------------------
# campaign files whose bytes are not a campaign
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name,data,needle", [
    ("binary", b"\x00\x01\x02\xff\xfe\x89PNG\r\n\x1a\n", "not UTF-8"),
    ("utf16", GOOD.encode("utf-16"), "UTF-16"),
    ("utf16be", b"\xfe\xff" + GOOD.encode("utf-16-be"), "UTF-16"),
    ("latin1", GOOD.replace('"t"', '"caf\u00e9 \u00e0 la quay"').encode("latin-1"), "not UTF-8"),
    ("nul", GOOD.encode() + b"\x00", "NUL"),
    ("badtoml", b"[campaign\nbase = ", "not valid TOML"),
])
def test_campaign_file_bytes_refused_with_one_line(tmp_path, capsys, fake_cli, name, data, needle):
    f = write(tmp_path / f"{name}.toml", data)
    rc, out, err = fake_cli(["campaign", str(f), "--workers", "0", "--no-progress"], capsys)
    assert_refused(rc, err, str(f), needle)
    assert not (tmp_path / f"{name}.db").exists()


def test_utf8_bom_is_accepted(tmp_path):
    f = write(tmp_path / "bom.toml", b"\xef\xbb\xbf" + GOOD.encode())
    assert len(Campaign.from_toml(f)) == 3


def test_directory_as_campaign_file(tmp_path, capsys, fake_cli):
    d = tmp_path / "dir.toml"
    d.mkdir()
    rc, out, err = fake_cli(["campaign", str(d), "--no-progress"], capsys)
    assert_refused(rc, err, str(d), "directory")


def test_missing_campaign_file(tmp_path, capsys, fake_cli):
    rc, out, err = fake_cli(["campaign", str(tmp_path / "nope.toml")], capsys)
    assert_refused(rc, err, "nope.toml", "no such file")


# ------------------------------------------------------------------------------------------
# --db targets
# ------------------------------------------------------------------------------------------
def test_db_at_a_directory(tmp_path, capsys, fake_cli):
    f = write(tmp_path / "c.toml", GOOD)
    rc, out, err = fake_cli(["campaign", str(f), "--db", str(tmp_path), "--workers", "0"], capsys)
    assert_refused(rc, err, "db", "directory")


@pytest.mark.parametrize("content", [b"x", b"hello, this is my thesis draft\n", b"\x89PNG\r\n\x1a\n" + b"\0" * 100,
                                     b"SQLite format 2\x00" + b"\0" * 100])
def test_db_at_a_file_that_is_not_a_database_is_never_overwritten(tmp_path, capsys, fake_cli, content):
    f = write(tmp_path / "c.toml", GOOD)
    target = write(tmp_path / "precious.txt", content)
    rc, out, err = fake_cli(["campaign", str(f), "--db", str(target), "--workers", "0", "--no-progress"], capsys)
    assert_refused(rc, err, "db", str(target), "not a SQLite database")
    assert target.read_bytes() == content
    assert not Path(str(target) + "-wal").exists()


def test_db_at_another_programs_sqlite_file_is_not_touched(tmp_path, capsys, fake_cli):
    f = write(tmp_path / "c.toml", GOOD)
    target = tmp_path / "other.sqlite"
    con = sqlite3.connect(target)
    con.execute("CREATE TABLE customers (id INTEGER, name TEXT)")
    con.execute("INSERT INTO customers VALUES (1, 'Ada')")
    con.commit()
    con.close()
    before = target.read_bytes()
    rc, out, err = fake_cli(["campaign", str(f), "--db", str(target), "--workers", "0", "--no-progress"], capsys)
    assert_refused(rc, err, "db", "not a campaign database", "customers")
    assert target.read_bytes() == before
    with pytest.raises(ConfigError, match="not a campaign database"):
        load_results(target)


def test_db_in_a_missing_folder(tmp_path, capsys, fake_cli):
    f = write(tmp_path / "c.toml", GOOD)
    rc, out, err = fake_cli(["campaign", str(f), "--db", str(tmp_path / "no" / "such" / "x.db"), "--workers", "0"],
                            capsys)
    assert_refused(rc, err, "db", "does not exist")


def test_empty_file_and_our_database_are_used(tmp_path, capsys, fake_cli):
    f = write(tmp_path / "c.toml", GOOD)
    empty = write(tmp_path / "empty.db", b"")
    rc, out, err = fake_cli(["campaign", str(f), "--db", str(empty), "--workers", "0", "--no-progress"], capsys)
    assert rc == 0, err
    assert len(load_results(empty)) == 3
    rc, out, err = fake_cli(["campaign", str(f), "--db", str(empty), "--workers", "0", "--no-progress"], capsys)
    assert rc == 0 and "3 skipped" in out
    con = sqlite3.connect(empty)
    assert dict(con.execute("SELECT name, value FROM meta"))["format"] == "docking.campaign"
    con.close()


def test_database_written_before_the_marker_is_still_ours(tmp_path):
    """A database of the first layout (meta.schema_version and runs, no format row) is accepted."""
    db = tmp_path / "old.db"
    run_tasks([{"wind.speed": 1.0}], db, base=BASE, run_fn=fake_run, workers=0, progress=False)
    con = sqlite3.connect(db)
    con.execute("DELETE FROM meta WHERE name = 'format'")
    con.execute("DROP TABLE claims")
    con.commit()
    con.close()
    s = run_tasks([{"wind.speed": 1.0}, {"wind.speed": 2.0}], db, base=BASE, run_fn=fake_run, workers=0,
                  progress=False)
    assert (s.skipped, s.done) == (1, 1)


# ------------------------------------------------------------------------------------------
# --scheduler
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("addr", ["", "tcp://", "tcp://host:notaport", "tcp://a b:1", "http://x:1", "tcp://h:70000",
                                  "\x00", "tcp://h:1/path"])
def test_malformed_scheduler(tmp_path, capsys, fake_cli, addr):
    f = write(tmp_path / "c.toml", GOOD)
    rc, out, err = fake_cli(["campaign", str(f), "--scheduler", addr, "--no-progress"], capsys)
    assert_refused(rc, err, "scheduler")


def test_unreachable_scheduler(tmp_path, capsys, fake_cli, monkeypatch):
    pytest.importorskip("distributed")
    from docking.campaign import executors
    monkeypatch.setattr(executors, "SCHEDULER_TIMEOUT_S", 0.5)
    f = write(tmp_path / "c.toml", GOOD)
    t0 = time.perf_counter()
    rc, out, err = fake_cli(["campaign", str(f), "--scheduler", "tcp://127.0.0.1:9", "--no-progress"], capsys)
    assert_refused(rc, err, "scheduler", "cannot connect", "127.0.0.1:9")
    assert time.perf_counter() - t0 < 20


# ------------------------------------------------------------------------------------------
# bounds: number of runs decided up front, axes lazy
# ------------------------------------------------------------------------------------------
def test_huge_range_axis_refused_at_once_with_number_and_limit(tmp_path, capsys, fake_cli):
    f = write(tmp_path / "huge.toml", f'[campaign]\nbase = "{BASE}"\n[[axis]]\nkey = "wind.seed"\n'
                                      f'range = [0, 100000000000]\n')
    t0 = time.perf_counter()
    rc, out, err = fake_cli(["campaign", str(f), "--workers", "0"], capsys)
    assert time.perf_counter() - t0 < 5
    assert_refused(rc, err, "max_runs", "100,000,000,000 runs", f"{DEFAULT_MAX_RUNS:,}")


def test_huge_product_and_linspace_are_lazy():
    a = Axis.linspace("wind.speed", 0.0, 1.0, 10 ** 12)
    assert len(a) == 10 ** 12 and a.value(10 ** 12 - 1) == 1.0 and a.value(0) == 0.0
    assert math.isclose(a.value(5 * 10 ** 11), 0.5, rel_tol=1e-9)
    with pytest.raises(ConfigError, match="1,000,000,000,000 runs"):
        Campaign(BASE, axes=[a])
    c = Campaign(BASE, axes=[a], max_runs=10 ** 12)           # allowed on request, still not expanded
    it = c.iter_tasks()
    assert next(it) == {"wind.speed": 0.0}
    with pytest.raises(ConfigError, match=r"2,000 runs \(40 x 50\)"):
        Campaign(BASE, axes=[Axis.grid("wind.speed", range(40)), Axis.grid("wind.seed", range(50))], max_runs=1999)


def test_max_runs_from_file_and_command_line(tmp_path, capsys, fake_cli):
    text = GOOD.replace('base = ', 'max_runs = 2\nbase = ')
    f = write(tmp_path / "m.toml", text)
    rc, out, err = fake_cli(["campaign", str(f), "--workers", "0", "--no-progress"], capsys)
    assert_refused(rc, err, "max_runs", "3 runs", "limit 2")
    rc, out, err = fake_cli(["campaign", str(f), "--workers", "0", "--no-progress", "--max-runs", "3"], capsys)
    assert rc == 0, err
    assert Campaign.from_toml(f, max_runs=5).max_runs == 5
    with pytest.raises(ConfigError, match="max_runs"):
        Campaign(BASE, max_runs=0)


def test_lazy_axes_give_the_same_runs_and_keys_as_listed_ones(tmp_path):
    lazy = Campaign(BASE, axes=[Axis.grid("wind.direction_from", range(0, 360, 90)),
                                Axis.linspace("wind.speed", 0.5, 2.0, 4)])
    listed = Campaign(BASE, axes=[Axis.grid("wind.direction_from", [0, 90, 180, 270]),
                                  Axis.grid("wind.speed", [0.5, 1.0, 1.5, 2.0])])
    assert lazy.tasks() == listed.tasks() and lazy.axes == listed.axes
    back = Campaign.from_toml(write(tmp_path / "l.toml", lazy.to_toml()))
    assert back.tasks() == lazy.tasks()
    assert "range = [0, 360, 90]" in lazy.to_toml()


def test_long_lists_are_not_echoed_whole():
    with pytest.raises(ConfigError) as e:
        Axis.grid("wind.speed", [1.0] * 10_000 + [float("nan")])
    assert len(str(e.value)) < 200
    with pytest.raises(ConfigError) as e:
        Axis.from_dict({"key": "wind.speed", "linspace": list(range(10_000))})
    assert len(str(e.value)) < 200 and "10000 entries" in str(e.value)


# ------------------------------------------------------------------------------------------
# Ctrl-C
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("workers", ["0", "2"])
def test_ctrl_c_prints_one_line_and_exits_130(tmp_path, workers):
    f = write(tmp_path / "slow.toml", f'[campaign]\nname = "slow"\nbase = "{BASE}"\n[[axis]]\nkey = "wind.speed"\n'
                                      f'linspace = [0.0, 2.0, 400]\n')
    # as in a terminal: SIGINT to the whole process group (the workers too), the default handler
    code = textwrap.dedent("""
        import signal, sys
        signal.signal(signal.SIGINT, signal.default_int_handler)
        import docking.api
        from tests.docking.campaign_fakes import sleepy_run
        docking.api.run_json = sleepy_run
        from docking.cli import main
        sys.exit(main(sys.argv[1:]))
    """)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.Popen([sys.executable, "-c", code, "campaign", str(f), "--workers", workers],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT, env=env, start_new_session=True)
    db = tmp_path / "slow.db"
    deadline = time.time() + 60
    while time.time() < deadline:               # wait until runs are being written
        time.sleep(0.2)
        try:
            if len(load_results(db)) >= 3:
                break
        except (FileNotFoundError, ConfigError, sqlite3.Error):
            pass
    os.killpg(p.pid, signal.SIGINT)
    out, err = p.communicate(timeout=60)
    err = err.decode()
    assert p.returncode == 130, err[-2000:]
    assert "Traceback" not in err
    text_lines = [ln for ln in err.replace("\r", "\n").splitlines() if ln.strip() and "run/s" not in ln
                  and "s/run" not in ln and "?run" not in ln]
    assert len(text_lines) == 1, text_lines
    assert "interrupted" in text_lines[0] and "run again" in text_lines[0]
    assert 3 <= len(load_results(db)) < 400


# ------------------------------------------------------------------------------------------
# concurrent writers: real processes
# ------------------------------------------------------------------------------------------
_WRITER = textwrap.dedent("""
    import json, sys, time
    from docking.campaign import Axis, Campaign, run_campaign
    from tests.docking.campaign_fakes import sleepy_run
    db, key, start = sys.argv[1], sys.argv[2], float(sys.argv[3])
    c = Campaign(base="s2_unb2_sw1_ff", axes=[Axis.grid(key, [0.25 * i for i in range(12)])],
                 fixed={"fake.sleep": 0.05}, name=key)
    while time.time() < start:
        time.sleep(0.002)
    s = run_campaign(c, db, run_fn=sleepy_run, workers=int(sys.argv[4]), progress=False)
    print(json.dumps({"done": s.done, "skipped": s.skipped, "elsewhere": s.claimed_elsewhere, "total": s.total}))
""")


def _start_writers(tmp_path, db, keys, workers="0"):
    log = tmp_path / "calls.log"
    env = {**os.environ, "PYTHONPATH": str(ROOT), LOG_ENV: str(log)}
    start = time.time() + 3.0                  # both past their imports, then go together
    procs = [subprocess.Popen([sys.executable, "-c", _WRITER, str(db), k, str(start), workers],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT, env=env) for k in keys]
    outs = []
    for p in procs:
        out, err = p.communicate(timeout=120)
        assert p.returncode == 0, err.decode()[-3000:]
        assert b"Traceback" not in err
        outs.append(json.loads(out.decode().strip().splitlines()[-1]))
    return outs, logged_calls(str(log))


def test_two_different_campaigns_started_together_on_a_new_database(tmp_path):
    db = tmp_path / "new.db"
    outs, calls = _start_writers(tmp_path, db, ["wind.speed", "wind.direction_from"])
    assert [o["done"] for o in outs] == [12, 12]
    rows = load_results(db)
    assert len(rows) == 24 and len(calls) == 24
    cols = {r[1] for r in sqlite3.connect(db).execute("PRAGMA table_info(runs)")}
    assert {"metric_impact_speed", "metric_clear_time"} <= cols


@pytest.mark.parametrize("workers", ["0", "2"])
def test_the_same_campaign_started_twice_computes_every_point_once(tmp_path, workers):
    db = tmp_path / "same.db"
    outs, calls = _start_writers(tmp_path, db, ["wind.speed", "wind.speed"], workers)
    assert len(calls) == 12, calls                          # each point computed exactly once
    assert len({json.dumps(c, sort_keys=True) for c in calls}) == 12
    assert sum(o["done"] for o in outs) == 12
    assert all(o["done"] + o["skipped"] + o["elsewhere"] == 12 for o in outs)
    assert all(o["done"] > 0 for o in outs)                 # they shared the work
    assert len(load_results(db)) == 12
    assert sqlite3.connect(db).execute("SELECT COUNT(*) FROM claims").fetchone()[0] == 0


def _claim(db, key, pid, host=None, at=None):
    con = sqlite3.connect(db)
    con.execute("INSERT INTO claims VALUES (?, ?, ?, ?, ?)",
                (key, "someone-else", host or __import__("socket").gethostname(), pid, at or time.time()))
    con.commit()
    con.close()


def test_a_live_claim_is_skipped_and_a_dead_one_taken_over(tmp_path, monkeypatch, call_log=None):
    db = tmp_path / "c.db"
    tasks = [{"wind.speed": v} for v in (1.0, 2.0, 3.0)]
    run_tasks([], db, base=BASE, run_fn=fake_run, workers=0, progress=False)      # make the database
    from docking.campaign import run_key
    keys = [run_key(BASE, t) for t in tasks]
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    try:
        _claim(db, keys[0], sleeper.pid)                            # a live writer on this host
        _claim(db, keys[1], dead.pid)                               # its process is gone
        _claim(db, keys[2], 1, host="elsewhere.example", at=time.time() - 2 * store_mod.CLAIM_TTL_S)
        s = run_tasks(tasks, db, base=BASE, run_fn=fake_run, workers=0, progress=False)
        assert (s.done, s.claimed_elsewhere) == (2, 1)
        assert "another campaign process" in str(s)
        assert {r["key"] for r in load_results(db)} == set(keys[1:])
    finally:
        sleeper.kill()
        sleeper.wait()
    s = run_tasks(tasks, db, base=BASE, run_fn=fake_run, workers=0, progress=False)   # claimant gone now
    assert (s.done, s.skipped, s.claimed_elsewhere) == (1, 2, 0)


# ------------------------------------------------------------------------------------------
# the report of a campaign
# ------------------------------------------------------------------------------------------
def test_report_success_map_and_metric_table(tmp_path):
    c = Campaign(BASE, axes=[Axis.grid("wind.speed", [1.0, 2.0, 3.0, 4.0]),
                             Axis.grid("wind.direction_from", [0, 180])], name="rep")
    s = run_campaign(c, tmp_path / "r.db", run_fn=fake_run, workers=0, progress=False)
    rows = load_results(tmp_path / "r.db", keys=s.keys)
    rep = campaign_report(rows, c)
    assert (rep.x, rep.y) == ("wind.speed", "wind.direction_from")
    assert rep.x_labels == ["1", "2", "3", "4"] and rep.y_labels == ["0", "180"]
    # fake_run succeeds iff wind.speed < 3
    assert rep.ok == [[1, 1, 0, 0], [1, 1, 0, 0]] and rep.n == [[1] * 4, [1] * 4]
    assert rep.status["ok"] == 4 and rep.status["failed"] == 4 and rep.causes["max_bounce"] == 4
    n, lo, mean, hi = rep.metrics["berthing_time"]                  # 120 + speed
    assert (n, lo, hi) == (8, 121.0, 124.0) and math.isclose(mean, 122.5)
    assert rep.metrics["clear_time"][0] == 8
    text = rep.to_text()
    assert "1/1" in text and "0/1" in text and "berthing_time" in text
    assert "| `berthing_time` | 8 |" in rep.to_markdown()
    rep2 = campaign_report(tmp_path / "r.db", axes=["wind.direction_from"])
    assert rep2.ok == [[2, 2]] and rep2.y is None
    with pytest.raises(ConfigError, match="axes"):
        campaign_report(rows, c, axes=["wind.nothing"])
    fig = rep.plot(tmp_path / "r.png")
    assert (tmp_path / "r.png").stat().st_size > 10_000 and fig is not None


def _aborting_run(scenario, overrides):
    """fake_run, but its failures are reported as the thesis controller's aborts: the words
    carry the abort time, the criterion is ``aborted``."""
    res = fake_run(scenario, overrides)
    if not res["success"]:
        res.update(failure=f"unberthing aborted at t = {200 + overrides['wind.speed']:.1f} s",
                   failed_criterion="aborted")
    return res


def test_report_counts_failures_by_the_criterion_not_by_the_words(tmp_path):
    c = Campaign(BASE, axes=[Axis.grid("wind.speed", [1.0, 3.0, 4.0, 5.0])], name="ab")
    run_campaign(c, tmp_path / "a.db", run_fn=_aborting_run, workers=0, progress=False)
    rows = load_results(tmp_path / "a.db")
    assert [r["failed_criterion"] for r in rows] == [None, "aborted", "aborted", "aborted"]
    assert len({r["failure"] for r in rows if r["failure"]}) == 3           # three different texts
    for rep in (campaign_report(rows, c), campaign_report(tmp_path / "a.db", c)):
        assert dict(rep.causes) == {"aborted": 3}
        assert "failed by: aborted 3" in rep.to_text()


def test_a_database_made_before_failed_criterion_gets_the_column_when_written(tmp_path):
    db = tmp_path / "old.db"
    c = Campaign(BASE, axes=[Axis.grid("wind.speed", [1.0, 4.0])], name="old")
    run_campaign(c, db, run_fn=_aborting_run, workers=0, progress=False)
    con = sqlite3.connect(db)                           # as the schema was before the column
    con.execute("ALTER TABLE runs DROP COLUMN failed_criterion")
    con.commit()
    con.close()
    rows = load_results(db)                             # a read does not change the file
    assert [r["failed_criterion"] for r in rows] == [None, None]
    assert dict(campaign_report(rows, c).causes) == {"unberthing aborted at t = 204.0 s": 1}
    c2 = Campaign(BASE, axes=[Axis.grid("wind.speed", [1.0, 4.0, 5.0])], name="old")
    run_campaign(c2, db, run_fn=_aborting_run, workers=0, progress=False)
    rows = load_results(db)
    assert [r["failed_criterion"] for r in rows] == [None, None, "aborted"]


def test_python_api_bad_task_lists_and_overrides_are_config_errors(tmp_path):
    import docking
    kw = dict(base=BASE, run_fn=fake_run, workers=0, progress=False)
    for tasks, field in [([5], "tasks[0]"), (["wind.speed=1"], "tasks[0]"), ({"wind.speed": 1.0}, "tasks"),
                         (None, "tasks")]:
        with pytest.raises(ConfigError) as e:
            run_tasks(tasks, tmp_path / "t.db", **kw)
        assert e.value.field == field
    for db in (5, None):
        with pytest.raises(ConfigError, match="db: must be a file name"):
            run_tasks([{"wind.speed": 1.0}], db, **kw)
    run_tasks([{"wind.speed": 1.0}], tmp_path / "ok.db", **kw)
    with pytest.raises(ConfigError, match="status: must be 'ok', 'failed' or 'error'"):
        load_results(tmp_path / "ok.db", status="bogus")
    with pytest.raises(ConfigError, match="keys: must be a sequence of run keys"):
        load_results(tmp_path / "ok.db", keys="abc")
    # a text value is what docking.run makes of it: '3' and 3.0 are one run, stored once, as 3
    s = run_tasks([{"wind.speed": "3"}, {"wind.speed": 3.0}], tmp_path / "s.db", **kw)
    assert s.done == 1 and s.duplicates == 1 and s.keys[0] == s.keys[1]
    assert load_results(tmp_path / "s.db")[0]["params"] == {"wind.speed": 3}
    from docking.campaign import run_key
    assert run_key(BASE, {"wind.speed": "3"}) == run_key(BASE, {"wind.speed": 3.0}) == s.keys[0]
    with pytest.raises(ConfigError, match="campaign.axes: must be a list of Axis objects"):
        Campaign(BASE, axes=Axis.grid("wind.speed", [1.0]))
    for overrides in ("wind.speed=3", 5, [("wind.speed", 3.0)]):
        with pytest.raises(ConfigError, match="overrides: must be a dict of dotted scenario keys"):
            docking.run(BASE, overrides)


def test_report_bins_a_sampled_axis(tmp_path):
    c = Campaign(BASE, axes=[Axis.uniform("wind.speed", 0.0, 6.0, n=60, seed=3)])
    run_campaign(c, tmp_path / "u.db", run_fn=fake_run, workers=0, progress=False)
    rep = campaign_report(tmp_path / "u.db", c)
    assert len(rep.x_labels) == 12 and sum(rep.n[0]) == 60
    assert rep.ok[0][-1] == 0 and rep.ok[0][0] == rep.n[0][0]      # fails above 3 m/s only


def test_cli_campaign_prints_the_report_and_plots(tmp_path, capsys, fake_cli):
    f = write(tmp_path / "c.toml", GOOD + '\n[[axis]]\nkey = "wind.direction_from"\nvalues = [0, 90]\n')
    png = tmp_path / "figs" / "map.png"
    png.parent.mkdir()
    rc, out, err = fake_cli(["campaign", str(f), "--workers", "0", "--no-progress", "--plot", str(png)], capsys)
    assert rc == 0, err
    assert "success map" in out and "wind.speed" in out and "berthing_time" in out
    assert png.stat().st_size > 10_000
    for bad in ("", "x.xyz", str(f) + "/x.png") + (("/proc/x.png",) if os.path.isdir("/proc/self") else ()):
        rc, out, err = fake_cli(["campaign", str(f), "--workers", "0", "--no-progress", "--plot", bad,
                                 "--db", str(tmp_path / "bad.db")], capsys)
        assert_refused(rc, err, "--plot")
    # refused before any run (access() lets root write into /proc; a key not in the campaign)
    for bad in (["--axes", "wind.nothing"], ["--axes", "wind.speed,wind.speed"]):
        rc, out, err = fake_cli(["campaign", str(f), "--workers", "0", "--no-progress", "--db",
                                 str(tmp_path / "bad.db")] + bad, capsys)
        assert_refused(rc, err, "--axes")
    assert not (tmp_path / "bad.db").exists()


def test_to_pandas_names_the_extra(tmp_path):
    run_tasks([{"wind.speed": 1.0}], tmp_path / "p.db", base=BASE, run_fn=fake_run, workers=0, progress=False)
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match=r"hybrid-docking\[pandas\]"):
            to_pandas(tmp_path / "p.db")
    else:
        assert len(to_pandas(tmp_path / "p.db")) == 1


def test_pyproject_declares_the_pandas_extra():
    import tomllib
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    assert any(d.startswith("pandas") for d in extras["pandas"])


# ------------------------------------------------------------------------------------------
# the envelope: one bar, directions, full-scale units
# ------------------------------------------------------------------------------------------
def _threshold_run(scenario, overrides):
    v = float(overrides["wind.speed"])
    ok = v < 2.0 + math.cos(math.radians(float(overrides["wind.direction_from"])))
    return {"success": ok, "termination": "T_END", "metrics": {}, "jumps": 0,
            "failed_criterion": None if ok else "clear_within", "failure": None if ok else "slow"}


def test_envelope_has_one_progress_bar_whose_total_only_falls(tmp_path, monkeypatch):
    from docking.envelope import envelope, search
    made = []

    class Bar:
        def __init__(self, name, total):
            self.n, self.total, self.totals, self.closed = 0, total, [total], False
            made.append(self)

        def update(self, k=1):
            self.n += k

        def set_postfix(self, **kw):
            pass

        def write(self, text):
            pass

        def set_total(self, total):
            self.total = max(int(total), self.n)
            self.totals.append(self.total)

        def close(self):
            self.closed = True

    monkeypatch.setattr(search, "_SearchBar", Bar)
    res = envelope(BASE, range(0, 360, 45), "UNB1:0.5", speeds=(0.0, 4.0), tol=0.25, db=tmp_path / "e.db",
                   workers=0, run_fn=_threshold_run, quasi=False, check_below=1, progress=True)
    assert len(made) == 1 and made[0].closed
    bar = made[0]
    depth = math.ceil(math.log2(4.0 / 0.25))
    assert bar.totals[0] == 8 * (2 + depth + 1)                      # the upper bound before any run
    assert all(a >= b for a, b in zip(bar.totals, bar.totals[1:]))    # refined downwards only
    assert bar.n == bar.total == res.runs_total                      # ends exactly at the runs used
    assert res.rounds == 1 + depth + 1


def test_envelope_accepts_any_iterable_of_directions(tmp_path):
    import numpy as np
    from docking.envelope import envelope, parse_directions
    assert parse_directions(range(0, 360, 90)) == [0.0, 90.0, 180.0, 270.0]
    assert parse_directions(np.arange(0, 360, 120)) == [0.0, 120.0, 240.0]
    assert parse_directions(d for d in (10, 20)) == [10.0, 20.0]
    assert parse_directions(45) == [45.0]
    for bad in (["north"], [True], [float("nan")], [], [400]):
        with pytest.raises(ConfigError, match="directions"):
            parse_directions(bad)
    res = envelope(BASE, range(0, 360, 90), "UNB1:0.5", speeds=(0, 4), tol=0.5, db=tmp_path / "d.db", workers=0,
                   run_fn=_threshold_run, quasi=False)
    assert res.directions == [0.0, 90.0, 180.0, 270.0]


def test_full_scale_units():
    from docking.envelope.report import KNOT, to_full_scale
    f = math.sqrt(30.0)
    assert to_full_scale(2.7, f, None) == 2.7
    assert math.isclose(to_full_scale(2.7, f, "m/s"), 14.79, rel_tol=1e-3)          # docs/envelopes.md
    assert math.isclose(to_full_scale(1.0, f, "knots"), f / KNOT) and math.isclose(KNOT, 0.514444, rel_tol=1e-6)
    # WMO: Beaufort 6 is 10.8-13.8 m/s, Beaufort 12 from 32.7 m/s
    assert 5.5 < to_full_scale(12.3 / f, f, "beaufort") < 6.5
    assert math.isclose(to_full_scale(0.836 * 12 ** 1.5 / f, f, "beaufort"), 12.0)
    with pytest.raises(ConfigError, match="units"):
        to_full_scale(1.0, f, "furlongs/fortnight")


def test_rose_in_knots_states_the_scale(tmp_path):
    from docking.envelope import envelope, plot_envelope
    res = envelope(BASE, [0, 90, 180, 270], "UNB1:0.5", speeds=(0, 4), tol=0.5, db=tmp_path / "k.db", workers=0,
                   run_fn=_threshold_run, quasi=False)
    fig = plot_envelope(res, tmp_path / "k.png", units="knots")
    texts = " ".join(t.get_text() for t in fig.texts) + fig._suptitle.get_text()
    assert "1:30" in texts and "kn" in texts and "5.48" in texts
    ax = fig.axes[0]
    top = max(max(line.get_ydata()) for line in ax.get_lines() if len(line.get_ydata()) > 2)
    assert math.isclose(top, max(r.speed for r in res.rows) * math.sqrt(30) / 0.5144444, rel_tol=1e-3)


def test_cli_envelope_units_and_ctrl_c_free_of_cycles():
    import importlib
    src = (ROOT / "docking" / "envelope").glob("*.py")
    for f in src:
        text = f.read_text()
        assert "argparse" not in text and "from ..cli" not in text and "docking.cli" not in text, f
    mod = importlib.import_module("docking.envelope")
    assert not hasattr(mod, "add_arguments") and not hasattr(mod, "cli_envelope")
    p = cli.build_parser()
    args = p.parse_args(["envelope", "--units", "beaufort"])
    assert args.units == "beaufort"


def test_envelope_bounds_decided_up_front(tmp_path):
    from docking.envelope import envelope
    from docking.envelope.search import MAX_ROUNDS
    t0 = time.perf_counter()
    with pytest.raises(ConfigError, match="tol.*bisection rounds"):
        envelope(BASE, [0], "UNB1:0.5", speeds=(0, 1e8), tol=1e-3, db=tmp_path / "a.db", workers=0,
                 run_fn=_threshold_run, quasi=False)
    with pytest.raises(ConfigError, match=r"max_runs.*up to 5,400,000 runs"):
        envelope(BASE, range(0, 360, 1), "UNB1:0.5", speeds=(0, 6), tol=6 / 2 ** 10, seeds=1000, db=tmp_path / "b.db",
                 workers=0, run_fn=_threshold_run, quasi=False, check_below=3)
    with pytest.raises(ConfigError, match="seeds"):
        envelope(BASE, [0], "UNB1:0.5", seeds=10 ** 12, db=tmp_path / "c.db", workers=0, run_fn=_threshold_run)
    assert time.perf_counter() - t0 < 5 and not (tmp_path / "a.db").exists()
    with pytest.raises(ConfigError, match="tol"):
        envelope(BASE, [0], "UNB1:0.5", speeds=(0, 4), tol=1e-7, db=tmp_path / "e.db", workers=0, run_fn=_threshold_run)
    res = envelope(BASE, [0, 180], "UNB1:0.5", speeds=(0, 1), tol=2e-6, db=tmp_path / "d.db",
                   workers=0, run_fn=_threshold_run, quasi=False, check_below=0, max_runs=200)
    assert res.rounds <= 1 + MAX_ROUNDS


def test_cli_envelope_tiny_tol_refused(tmp_path, capsys, fake_cli):
    rc, out, err = fake_cli(["envelope", "--tol", "1e-300", "--workers", "0", "--out", str(tmp_path / "o")], capsys)
    assert_refused(rc, err, "tol", "m/s")
