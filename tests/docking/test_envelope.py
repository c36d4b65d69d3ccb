"""Capability envelopes (docking.envelope): bisection, resume, seeds, quasi-static balance, CLI."""

import csv
import math

import pytest

from docking import cli
from docking.envelope import (OPERATIONS, _op_verdict, envelope, parse_directions, parse_method, parse_methods,
                              quasi_static)
from docking.errors import ConfigError
from docking.wind import CS3_WINDAGE, RHO_AIR

BASE = "s2_unb1_reset05"


def threshold(direction):
    """Synthetic envelope: a different limit in every direction, 1..5 m/s."""
    return 3.0 + 2.0 * math.cos(math.radians(direction))


CALLS = []


def fake_run(scenario, overrides):
    """Succeeds iff wind.speed < threshold(direction); a seed of 0 fails above 1 m/s."""
    CALLS.append(dict(overrides))
    v = float(overrides["wind.speed"])
    d = float(overrides["wind.direction_from"])
    lim = threshold(d)
    if overrides.get("wind.spectrum") == "norsok" and overrides.get("wind.seed") == 0:
        lim = min(lim, 1.0)
    ok = v < lim
    return {"scenario": scenario, "success": ok, "termination": "T_END", "jumps": 0, "modes": [],
            "metrics": {"clear_time": None if not ok else 250.0}, "wall_time_s": 0.0, "config": {},
            "failed_criterion": None if ok else "clear_within",
            "failure": None if ok else f"not clear at {v} m/s"}


def band_run(scenario, overrides):
    """Non-monotone: fails in 0.8..1.6 m/s and above 4 m/s."""
    v = float(overrides["wind.speed"])
    ok = not (0.8 <= v <= 1.6) and v < 4.0
    return {"success": ok, "termination": "T_END", "metrics": {}, "jumps": 0,
            "failed_criterion": None if ok else "no_recontact", "failure": None if ok else "slam"}


def test_bisection_matches_a_known_threshold_per_direction(tmp_path):
    dirs = list(range(0, 360, 30))
    res = envelope(BASE, dirs, "UNB1:0.5,UNB2:SW1", speeds=(0.0, 6.0), tol=0.05, db=tmp_path / "e.db",
                   workers=0, run_fn=fake_run, quasi=False, check_below=0)
    for m in ("UNB1:0.5", "UNB2:SW1"):
        for d in dirs:
            r = res.row(m, d)
            assert r.status == "bracketed"
            assert r.speed < threshold(d) <= r.first_fail
            assert r.first_fail - r.speed <= 0.05 + 1e-9
            assert r.limited_by == "clear_within" and "not clear" in r.failure
    # direction-parallel: one round for both ends, then one per halving, whatever the directions
    assert res.rounds == 1 + math.ceil(math.log2(6.0 / 0.05))
    assert not res.violations


def test_rerun_resumes_from_the_db_and_runs_nothing_new(tmp_path):
    kw = dict(speeds=(0.0, 6.0), tol=0.2, db=tmp_path / "e.db", workers=0, run_fn=fake_run, quasi=False)
    first = envelope(BASE, [0, 90, 200], "UNB1:0.1", **kw)
    assert first.runs_executed == first.runs_total > 0
    CALLS.clear()
    again = envelope(BASE, [0, 90, 200], "UNB1:0.1", **kw)
    assert again.runs_executed == 0 and CALLS == []
    assert again.speeds_of("UNB1:0.1") == first.speeds_of("UNB1:0.1")


def test_zero_wind_is_one_run_per_method(tmp_path):
    CALLS.clear()
    envelope(BASE, [0, 90, 180], "UNB1:0.1", speeds=(0.0, 2.0), tol=1.0, db=tmp_path / "e.db", workers=0,
             run_fn=fake_run, quasi=False, check_below=0)
    assert sum(1 for c in CALLS if c["wind.speed"] == 0) == 1


def test_seed_fraction_logic(tmp_path):
    # seed 0 fails above 1 m/s: 19 of 20 seeds is 95 % -> the mean-wind threshold holds
    CALLS.clear()
    kw = dict(speeds=(0.0, 6.0), tol=0.1, workers=0, run_fn=fake_run, quasi=False, check_below=0)
    r20 = envelope(BASE, [90], "UNB2:SW1", seeds=20, db=tmp_path / "a.db", **kw).row("UNB2:SW1", 90)
    assert r20.speed < 3.0 <= r20.first_fail and r20.fraction_at_fail == 0.0
    assert r20.fraction_at_speed == pytest.approx(0.95)
    # 9 of 10 is 90 % < 95 %: limited by seed 0
    r10 = envelope(BASE, [90], "UNB2:SW1", seeds=10, db=tmp_path / "b.db", **kw).row("UNB2:SW1", 90)
    assert r10.speed < 1.0 <= r10.first_fail and r10.fraction_at_fail == pytest.approx(0.9)
    # requiring every seed
    r1 = envelope(BASE, [90], "UNB2:SW1", seeds=20, quantile=1.0, db=tmp_path / "a.db",
                  **kw).row("UNB2:SW1", 90)
    assert r1.speed < 1.0 <= r1.first_fail
    assert all(c.get("wind.spectrum") in ("norsok", "none") for c in CALLS)


def test_monotonicity_violation_is_reported(tmp_path):
    res = envelope(BASE, [0], "UNB1:0.5", speeds=(0.0, 6.0), tol=0.05, db=tmp_path / "e.db", workers=0,
                   run_fn=band_run, quasi=False, check_below=3)
    r = res.row("UNB1:0.5", 0)
    assert r.speed < 4.0 <= r.first_fail
    assert r.violations and 0.8 <= r.violations[0][0] <= 1.6 and r.violations[0][2] == "no_recontact"
    assert "Monotonicity violations" in res.to_markdown()


def split_run(scenario, overrides):
    """UNB1:0.5 fails only at 3 m/s (not monotone); UNB1:0.1 succeeds below 2 m/s."""
    CALLS.append(dict(overrides))
    v = float(overrides["wind.speed"])
    ok = v < 2.0 if float(overrides["unberthing.reset_distance"]) == 0.1 else v != 3.0
    return {"scenario": scenario, "success": ok, "termination": "T_END", "jumps": 0, "modes": [], "metrics": {},
            "wall_time_s": 0.0, "config": {}, "failed_criterion": None if ok else "clear_within",
            "failure": None if ok else f"not clear at {v} m/s"}


def test_a_pairs_checks_run_with_the_next_round_once_its_result_is_final(tmp_path):
    """The monotonicity check below a result known after round 0 (above the range) runs with the first
    bisection round, beside the other method's midpoint at the same wind (one departure prefix), not
    in a round after the bisection; results and violations are those of the bisection as it stands."""
    CALLS.clear()
    res = envelope(BASE, [0], "UNB1:0.5,UNB1:0.1", speeds=(0.0, 6.0), tol=0.75, db=tmp_path / "e.db",
                   workers=0, run_fn=split_run, quasi=False, check_below=1)
    order = [(c["unberthing.reset_distance"], c["wind.speed"]) for c in CALLS]
    a, b = res.row("UNB1:0.5", 0), res.row("UNB1:0.1", 0)
    assert a.status == "above_range" and a.speed == 6.0
    assert a.violations == [(3.0, 0.0, "clear_within")]                # its check, run early, counted
    assert b.status == "bracketed" and (b.speed, b.first_fail) == (1.5, 2.25) and not b.violations
    # round 0 (both ends of both pairs); round 1: UNB1:0.1's midpoint and UNB1:0.5's check, both at
    # 3 m/s; then UNB1:0.1's midpoints 1.5 and 2.25 m/s, and its check at half its result, last
    assert set(order[:4]) == {(0.5, 0.0), (0.5, 6.0), (0.1, 0.0), (0.1, 6.0)}
    assert set(order[4:6]) == {(0.5, 3.0), (0.1, 3.0)}
    assert order[6:] == [(0.1, 1.5), (0.1, 2.25), (0.1, 0.75)]
    assert res.runs_total == len(order) == 9 and res.rounds == 5


def test_operation_verdicts():
    def row(crit):
        return {"status": "failed" if crit else "ok", "result": {"success": crit is None,
                                                                  "failed_criterion": crit, "failure": crit}}
    un, hold, berth = (OPERATIONS[k].judged for k in ("unberthing", "holding", "berthing"))
    assert _op_verdict(row(None), un)[0]
    assert not _op_verdict(row("clear_within"), un)[0]
    assert _op_verdict(row("clear_within"), hold)[0]          # holding does not judge the departure
    assert not _op_verdict(row("max_bounce"), hold)[0]
    assert _op_verdict(row("max_bounce"), berth)[0]
    assert not _op_verdict(row("max_impact_speed"), berth)[0]
    assert _op_verdict({"status": "error", "error_type": "ValueError", "error": "x"}, un)[1] == "error:ValueError"


def test_quasi_static_holding_against_hand_computation():
    # wind from the north at berth heading 90 deg is a beam wind from port, off the north wall:
    # b_max = 1/2 rho U^2 CD_t A_Lw; from the east a head wind off the east wall: CD_lAF_head A_Fw
    q = 0.5 * RHO_AIR
    u_north = math.sqrt(1.0 / (q * CS3_WINDAGE.CD_t * CS3_WINDAGE.A_Lw))
    u_east = math.sqrt(1.0 / (q * CS3_WINDAGE.CD_lAF_head * CS3_WINDAGE.A_Fw))
    lit = {"berthing.hold": False}                            # the thesis's constant force (4.3)
    out = quasi_static(BASE, [0, 90, 225], "base", operation="holding", fixed=lit)["base"]
    assert out[0][0] == pytest.approx(u_north, abs=1e-3) and out[0][1].endswith("wall0")
    assert out[1][0] == pytest.approx(u_east, abs=1e-3) and out[1][1].endswith("wall1")
    assert out[2][1] is None                                  # onshore wind: always held
    two = quasi_static(BASE, [0], "base", operation="holding", fixed={**lit, "berthing.bias": 2.0})["base"]
    assert two[0][0] == pytest.approx(math.sqrt(2.0) * u_north, abs=1e-3)
    # holding (the default): the thrusters counter the wind up to their limit, 10 N = bias 1 N + 9 N
    held = quasi_static(BASE, [0, 90, 225], "base", operation="holding")["base"]
    assert held[0][0] == pytest.approx(3.0 * u_north, abs=1e-3) and held[0][1] == "hold_thrust_limit"
    assert held[1][0] == pytest.approx(3.0 * u_east, abs=1e-3) and held[1][1] == "hold_thrust_limit"
    assert held[2][1] is None


def test_quasi_static_unberthing_balances():
    q = quasi_static(BASE, [0, 225], "UNB1:0.1,UNB1:adaptive,UNB2:SW2,UNB2:SW2:ff", operation="unberthing")
    # onshore wind from the SW: a 0.1 m reset pulls less than the wind; adaptive and ff only thrust-limited
    assert q["UNB1:0.1"][1][1].startswith("pull_vs_onshore_wind")
    assert q["UNB1:adaptive"][1][0] > 2 * q["UNB1:0.1"][1][0]
    assert q["UNB2:SW2"][1][1].startswith("reverse_bias")
    assert q["UNB2:SW2:ff"][1][0] > q["UNB2:SW2"][1][0]
    # offshore wind: only the DP capacity limits
    assert all(v[0][1].startswith("dp_capacity") for v in q.values())


def test_method_specs():
    m = parse_method("UNB1:0.5")
    assert m.overrides["unberthing.reset_distance"] == 0.5 and m.overrides["unberthing.method"] == "UNB1"
    a = parse_method("UNB1:adaptive:0.2").overrides
    assert a["unberthing.adaptive_reset"] is True and a["unberthing.reset_distance"] == 0.2
    f = parse_method("UNB2:SW2:ff=0.8:berthing.bias=2").overrides
    assert f["unberthing.switch"] == "SW2" and f["unberthing.feedforward_accuracy"] == 0.8
    assert f["unberthing.wind_feedforward"] is True and f["berthing.bias"] == 2
    assert parse_method("UNB2:SW1").overrides["unberthing.wind_feedforward"] is False
    assert [x.label for x in parse_methods("UNB1:none, UNB2:SW1:ff")] == ["UNB1:none", "UNB2:SW1:ff"]


@pytest.mark.parametrize("spec, field", [("UNB3:0.5", "methods[0]"), ("UNB1:abc", "methods[0]"),
                                         ("UNB1", "methods[0]"), ("UNB2:SW3", "methods[0]"),
                                         ("UNB2:SW1:fast", "methods[0]"), ("UNB1:-1", "methods[0]")])
def test_bad_method_specs_raise_config_error_naming_the_field(spec, field):
    with pytest.raises(ConfigError) as e:
        parse_methods(spec)
    assert e.value.field == field and spec.split(":")[0] in str(e.value)


def test_bad_arguments(tmp_path):
    kw = dict(db=tmp_path / "e.db", workers=0, run_fn=fake_run, quasi=False, validate=True)
    with pytest.raises(ConfigError, match="methods\\[1\\]"):
        envelope(BASE, [0], "UNB1:0.5,UNB2:SWX", **kw)
    with pytest.raises(ConfigError, match="speeds"):
        envelope(BASE, [0], "UNB1:0.5", speeds=(3.0, 1.0), **kw)
    with pytest.raises(ConfigError, match="operation"):
        envelope(BASE, [0], "UNB1:0.5", operation="mooring", **kw)
    with pytest.raises(ConfigError, match="wind.sped"):
        envelope(BASE, [0], "UNB1:0.5", fixed={"wind.sped": 1}, **kw)
    with pytest.raises(ConfigError, match="directions"):
        envelope(BASE, "0:360", "UNB1:0.5", **kw)


def test_refused_before_any_run(tmp_path):
    kw = dict(db=tmp_path / "e.db", workers=0, run_fn=fake_run, quasi=False, validate=True)
    # a fixed or a method's own key that the envelope sweeps would be overwritten in every run
    for fixed, method, field in [({"wind.speed": 3.0}, "UNB1:0.5", "fixed.wind.speed"),
                                 ({}, "UNB1:0.5:wind.direction_from=0", "methods[UNB1:0.5:wind.direction_from=0]"
                                                                         ".wind.direction_from")]:
        with pytest.raises(ConfigError) as e:
            envelope(BASE, [0], method, fixed=fixed, **kw)
        assert e.value.field == field
    with pytest.raises(ConfigError) as e:
        envelope(BASE, [0], "UNB1:0.5", fixed={"wind.seed": 3}, seeds=2, **kw)
    assert e.value.field == "fixed.wind.seed"
    # a speed the scenario refuses (above the 1:30 vessel's 10.95 m/s), not run as a failure
    with pytest.raises(ConfigError) as e:
        envelope(BASE, [0], "UNB1:0.5", speeds=(0, 100), **kw)
    assert e.value.field == "speeds" and "10.95" in str(e.value)
    # a bad fixed key is the fixed key's, not the first method's
    with pytest.raises(ConfigError) as e:
        envelope(BASE, [0], "UNB1:0.5", fixed={"wind.sped": 1}, **kw)
    assert e.value.field == "wind.sped"
    with pytest.raises(ConfigError) as e:
        envelope(BASE, [0], "UNB1:0.5", dask_local=0, **kw)
    assert e.value.field == "dask_local"
    with pytest.raises(ConfigError) as e:
        envelope(BASE, [0], "UNB1:0.5", workers=-1, db=tmp_path / "e.db", run_fn=fake_run, quasi=False)
    assert e.value.field == "workers"
    # a step that would make 1e9 directions is refused before they are made (not out of memory)
    for d in ("0:1:1e-9", "0:360:1e-5"):
        with pytest.raises(ConfigError, match="more than 100000 directions"):
            parse_directions(d)


def test_python_api_bad_types_are_config_errors_and_row_lookups_say_what_there_is(tmp_path):
    kw = dict(db=tmp_path / "e.db", workers=0, run_fn=fake_run, quasi=False)
    for methods, field in [(5, "methods"), ([("x", 5)], "methods[0]"), ([(5, {})], "methods[0]")]:
        with pytest.raises(ConfigError) as e:
            envelope(BASE, [0], methods, **kw)
        assert e.value.field == field
    with pytest.raises(ConfigError, match="db: must be a file name"):      # it made a file named '5'
        envelope(BASE, [0], "UNB1:0.5", **{**kw, "db": 5})
    for speeds in (4, ("0", "4"), (0, 4, 8)):
        with pytest.raises(ConfigError, match="speeds: must be"):
            envelope(BASE, [0], "UNB1:0.5", speeds=speeds, **kw)
    res = envelope(BASE, [0, 180], "UNB1:0.5", speeds=(0, 4), tol=2.0, check_below=0, **kw)
    assert res.row("UNB1:0.5", 180) is res.row("UNB1:0.5", -180) is res.row("UNB1:0.5", 540)
    with pytest.raises(KeyError, match="no direction 90 deg in this envelope; directions: 0, 180"):
        res.row("UNB1:0.5", 90)
    with pytest.raises(KeyError, match="no method 'UNB2' in this envelope; methods: UNB1:0.5"):
        res.row("UNB2", 0)


def test_cli_writes_png_csv_md(tmp_path, capsys):
    out = tmp_path / "env"
    rc = cli.main(["envelope", BASE, "--methods", "UNB2:SW1", "--directions", "0,200", "--speeds", "0:3",
                   "--tol", "1.5", "--workers", "0", "--check-below", "0", "--set", "sim.t_end=300",
                   "--out", str(out), "--no-progress"])
    assert rc == 0
    for name in ("envelope.png", "envelope.csv", "envelope.md", "envelope.db"):
        assert (out / name).stat().st_size > 0
    rows = list(csv.DictReader(open(out / "envelope.csv")))
    assert [r["direction_from_deg"] for r in rows] == ["0", "200"]
    assert all(r["quasi_static_u10"] for r in rows)
    text = capsys.readouterr().out
    assert "| from (deg) |" in text and "`UNB2:SW1`" in text


def test_cli_bad_method_exits_2(tmp_path, capsys):
    rc = cli.main(["envelope", "--methods", "UNB1:0.5,UNB9", "--out", str(tmp_path), "--workers", "0"])
    assert rc == 2
    assert "methods[1]" in capsys.readouterr().err


def seed_text_run(scenario, overrides):
    """Fails for gust seeds >= 2 above 1 m/s, the failure text naming the seed."""
    seed = int(overrides.get("wind.seed", 0))
    ok = float(overrides["wind.speed"]) <= 1.0 or seed < 2
    return {"success": ok, "termination": "T_END", "metrics": {}, "jumps": 0,
            "failed_criterion": None if ok else "clear_within", "failure": None if ok else f"seed {seed}"}


def test_reported_failure_is_the_first_failing_seed_in_seed_order(tmp_path):
    # the runs are sent sorted by wind (text order of the seed: "10" before "2"); the point's report
    # is made in seed order, so it names seed 2, the first that fails
    res = envelope(BASE, [90], "UNB1:0.5", speeds=(0.0, 4.0), tol=4.0, seeds=12, quantile=0.5,
                   db=tmp_path / "s.db", workers=0, run_fn=seed_text_run, quasi=False, check_below=0)
    r = res.row("UNB1:0.5", 90)
    assert r.first_fail == 4.0 and r.failure == "seed 2"


class _Bar:
    """Stands in for the envelope's progress bar: records every total it is given."""

    def __init__(self, name, total):
        self.n, self.total, self.totals = 0, total, [(0, total)]

    def update(self, k=1):
        self.n += k

    def set_total(self, total):
        self.total = max(int(total), self.n)
        self.totals.append((self.n, self.total))

    def set_postfix(self, **kw):
        pass

    def write(self, text):
        pass

    def close(self):
        pass


@pytest.mark.parametrize("check_below", [0, 1, 2])
def test_the_progress_total_stays_an_upper_bound_while_checks_wait(tmp_path, monkeypatch, check_below):
    """Checks queued for the next round count in the bar's total until they have run: the total never
    drops below the runs the envelope makes (it did when a pair's checks were taken off on queuing)."""
    from docking.envelope import search
    bars = []
    monkeypatch.setattr(search, "_SearchBar", lambda name, total: bars.append(_Bar(name, total)) or bars[-1])
    res = envelope(BASE, [0, 90, 180], "UNB1:0.5,UNB1:0.1", speeds=(0.0, 2.0), tol=0.5, db=tmp_path / "e.db",
                   workers=0, run_fn=fake_run, quasi=False, check_below=check_below, progress=True)
    (bar,) = bars
    assert bar.n == res.runs_total
    assert all(total >= res.runs_total for _, total in bar.totals), bar.totals
    assert any(s.status == "above_range" for s in res.rows) and any(s.status == "bracketed" for s in res.rows)
