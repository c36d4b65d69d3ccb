"""The autonomous ferry (docking/ferry.py): mode order, resets, guidance bound, per-docking metrics."""

import copy
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from docking import ferry, scenario
from docking.errors import ConfigError


@pytest.fixture(scope="module")
def calm():
    return ferry.run_ferry("ferry_shuttle", {"wind.speed": 0.0, "ferry.round_trips": 1})


@pytest.fixture(scope="module")
def calm3():
    return ferry.run_ferry("ferry_shuttle", {"wind.speed": 0.0})


@pytest.fixture(scope="module")
def windy3():
    return ferry.run_ferry("ferry_shuttle")          # the thesis's 2.7 m/s from the south, 3 round trips


def test_ferry_keys_are_declared_once_in_the_schema():
    from docking import schema
    cfg = scenario.load("ferry_shuttle")
    assert cfg["ferry"]["round_trips"] == 3 and cfg["wind"]["speed"] == 2.7
    assert cfg["control"]["controller"] == "ferry"
    with pytest.raises(ConfigError, match="ferry.lookahed: unknown scenario key"):
        scenario.load("ferry_shuttle", {"ferry.lookahed": 3})
    with pytest.raises(ConfigError, match=r"ferry.round_trips: must be an integer in \[1, 50\]"):
        scenario.load("ferry_shuttle", {"ferry.round_trips": 0})
    with pytest.raises(ConfigError, match=r"ferry.waypoints\[1\]"):
        scenario.load("ferry_shuttle", {"ferry.waypoints": [[3, 7], [4]]})
    with pytest.raises(ConfigError, match="ferry.approach_speed"):
        scenario.load("ferry_shuttle", {"ferry.approach_speed": 0.9})
    cfg = scenario.load("ferry_shuttle", {"ferry.waypoints": [[3, 7], [30, 11]]})
    with pytest.raises(ConfigError, match=r"ferry.waypoints\[1\].*infinite"):
        ferry.FerryPlan.from_config(cfg)
    with pytest.raises(ConfigError, match="ferry.beta_a: the walls through ferry.quay_a enclose no water"):
        scenario.load("ferry_shuttle", {"ferry.beta_a": [0, 180]})
    # a wall given twice (its contact equations were singular: LinAlgError as an internal error)
    with pytest.raises(ConfigError, match="ferry.beta_a: walls 0 and 1 are one wall"):
        ferry.FerryPlan.from_config(scenario.load("ferry_shuttle", {"ferry.beta_a": [0, 0]}))
    same = {"ferry.round_trips": 1, "ferry.quay_a": [60, -10], "ferry.berth_a": [60, -10, 270],
            "ferry.beta_a": [0, 270]}
    with pytest.raises(ConfigError, match="ferry.quay_b: walls 0 and 2 are one wall.*one of quay A's"):
        ferry.FerryPlan.from_config(scenario.load("ferry_shuttle", same))
    # one declaration: the ferry's key table is the schema's [ferry] table, each with unit and source
    assert ferry.FERRY_KEYS == tuple(k for k in schema.KEYS if k.table == "ferry") and len(ferry.FERRY_KEYS) == 22
    for k in ferry.FERRY_KEYS:
        assert k.source and k.doc
        assert scenario.load("s1_unb1_noreset")["ferry"][k.name.split(".")[1]] == k.default
    assert "ferry.headway" in schema.describe("ferry")


def test_the_run_ends_at_the_timetable_within_the_schema_bounds():
    # 3 round trips: 100 + 6 x 520 = 3220 s; sim.t_end (3600 s in the file) only bounds it
    with pytest.raises(ConfigError, match=r"sim.t_end: must be >= the ferry's timetable end.*= 3220 s"):
        ferry.run_ferry("ferry_shuttle", {"sim.t_end": 3000.0})
    with pytest.raises(ConfigError, match=r"set sim.t_end = 4260 and sim.allow_long = true"):
        ferry.run_ferry("ferry_shuttle", {"ferry.round_trips": 4})
    with pytest.raises(ConfigError, match=r"sim.t_end: must be in \(0, 3600\] s"):
        scenario.load("ferry_shuttle", {"sim.t_end": 4300.0})


def test_registered_beside_the_thesis_controller():
    from docking import platform
    spec = platform.get_controller("ferry")
    assert spec.factory is ferry.ferry_controller and spec.judge is ferry.evaluate
    assert {"thesis", "ferry"} <= set(platform.controller_names())
    assert spec.mode_names({}) == ("APPROACH", "QUAY", "UNBERTH", "DEPART", "TRANSIT")
    assert spec.phase_numbers({}) == {"berthed": 2, "departed": 3, "handover": 4}


def test_quays_far_apart_and_different():
    plan = ferry.FerryPlan.from_config(scenario.load("ferry_shuttle"))
    (na, ea, pa), (nb, eb, pb) = plan.berths
    assert math.hypot(nb - na, eb - ea) >= 20 * plan.vessel.L_pp
    assert abs(ferry._wrap(pb - pa)) > math.radians(90)


_K = ferry.FERRY_STATE.index("k")
_MODE = ferry.FERRY_STATE.index("mode")


@settings(max_examples=200, deadline=None)
@given(k=st.integers(0, 6), mode=st.integers(1, 5), unb2=st.booleans(),
       pose=st.tuples(st.floats(-5, 65), st.floats(-12, 12), st.floats(-7, 7)),
       vel=st.tuples(st.floats(-0.5, 0.5), st.floats(-0.2, 0.2), st.floats(-0.1, 0.1)))
def test_every_supervisor_jump_raises_the_phase_by_one(k, mode, unb2, pose, vel):
    cfg = scenario.load("ferry_shuttle", {"unberthing.method": "UNB2" if unb2 else "UNB1"})
    sup = ferry.FerrySupervisor(ferry.FerryPlan.from_config(cfg))
    x = sup.initial_state(ferry.start_pose(sup.plan))
    x[_K], x[_MODE] = float(k), float(mode)
    x[ferry.FERRY_STATE.index("leg")] = float(k)
    u = list(pose) + list(vel) + [500.0, 0.3, -0.2, 0.01, 1.0, 0.5, 0.1, 3.0]
    y = sup.jump(x, u)
    before, after = 5 * k + mode, 5 * int(y[_K]) + int(y[_MODE])
    assert after == before + 1
    assert y[ferry.FERRY_STATE.index("t_mode")] == 0.0
    if mode == 5:       # a new docking: reference at the current pose and velocity, integrator and memories zero
        assert y[0:3] == pytest.approx(pose)
        c, s = math.cos(pose[2]), math.sin(pose[2])
        assert y[3:6] == pytest.approx((c * vel[0] - s * vel[1], s * vel[0] + c * vel[1], vel[2]))
        assert list(y[6:12]) == [0.0] * 6 and list(y[14:20]) == [0.0] * 6
        assert tuple(y[20:23]) == sup.plan.berths[(k + 1) % 2]


@pytest.mark.parametrize("run", ["calm", "calm3", "windy3"])
def test_trip_mode_order_and_every_docking_within_the_thesis_criteria(run, request):
    res = request.getfixturevalue(run)
    r = res.details
    S = r.signals
    assert r.solution.termination.value == "T_END" and res.solution.t_final == pytest.approx(r.plan.t_end)
    assert ferry.check_mode_order(S["k"], S["mode"], r.plan.n_dockings) is None
    assert S["k"][-1] == r.plan.n_dockings - 1 and S["mode"][-1] == 2     # moored at A at the end
    assert r.success and r.schedule_kept, r.failure
    assert res.success and res.failure is None
    n = r.config["ferry"]["round_trips"]
    assert len(r.dockings) == 2 * n + 1 and [d["quay"] for d in r.dockings] == list("AB" * n + "A")
    for d in r.dockings:
        if d["docking"] > 0:
            assert d["touched"] and d["max_bounce"] <= 0.15
            assert 0 < d["impact_speed"] < 0.1 and 60 < d["berthing_duration"] < 200
        if d["docking"] < 2 * n:
            assert d["clear_duration"] <= 60.0 and not d["recontact"]
            assert d["unberthing_start"] == pytest.approx(r.plan.scheduled_departure(d["docking"]), abs=1e-6)
    # the platform's mode list (RunResult.modes) names the ferry's modes
    assert [m["name"] for m in res.modes[:6]] == ["QUAY", "UNBERTH", "DEPART", "TRANSIT", "APPROACH", "QUAY"]


def test_check_mode_order_refuses_a_skip_and_a_step_back():
    k = np.array([0, 0, 0, 0, 1, 1])
    assert ferry.check_mode_order(k, np.array([2, 3, 4, 5, 1, 2]), 3) is None
    assert "skips" in ferry.check_mode_order(k, np.array([2, 3, 5, 5, 1, 2]), 3)
    assert "skips or goes back" in ferry.check_mode_order(np.array([0, 0, 0]), np.array([2, 3, 2]), 3)
    assert "beyond" in ferry.check_mode_order(np.array([0, 0, 0, 0, 1, 1, 1]), np.array([2, 3, 4, 5, 1, 2, 3]), 2)


def test_reset_at_each_new_docking(calm):
    S, X = calm.details.signals, np.asarray(calm.solution.x)
    names = calm.loop.system.state_names
    iz = [names.index(f"ctrl.ferry.z{c}") for c in ("N", "E", "psi")]
    starts = np.flatnonzero(np.diff(S["k"]) == 1) + 1
    assert len(starts) == 2
    for i in starts:
        assert S["mode"][i] == 1 and np.all(X[i, iz] == 0.0)
        assert (S["Nd"][i], S["Ed"][i]) == pytest.approx((S["N"][i], S["E"][i]))
        # the integrator had been used in the docking before (it is a real reset)
        assert np.any(X[i - 1, iz] != 0.0)


def test_guidance_cross_track_bound_and_waypoint_jumps(calm):
    S = calm.details.signals
    plan = calm.details.plan
    R = calm.config["ferry"]["acceptance_radius"]
    for leg in range(2):
        tr = (S["k"] == leg) & (S["mode"] == 5)
        ye = np.abs(S["y_e"][tr])
        # LOS never lets the error grow past its value at the start of transit plus 1 m, and brings it in
        assert ye.max() <= ye[0] + 1.0 and ye.max() <= 2.0
        wp = S["wp"][tr]
        assert wp[0] == 1 and wp[-1] == len(plan.route) - 1 and np.all(np.diff(wp) >= 0)
    # the guidance block jumped once per switch plus once per new leg, and the plots can tell it
    c = S["counters"]["guidance"]
    assert c[-1] == 2 * ((len(plan.route) - 2) + 1)
    # ... and the solver's jump labels name it (the platform's controller is one subsystem, ctrl)
    labels = calm.solution.jump_labels
    assert sum("ctrl.guidance" in lab for lab in labels) == c[-1]
    assert sum("ctrl.transit" in lab for lab in labels) == S["counters"]["transit"][-1] == 3
    assert sum("ctrl.ferry" in lab for lab in labels) == S["counters"]["ferry"][-1]
    assert sum(lab == "plant" or "plant" in lab.split(" & ") for lab in labels) == S["counters"]["plant"][-1]
    m = calm.details.legs[0]
    assert m["cross_track_max"] < 2.0 and 0 < m["cross_track_rms"] < m["cross_track_max"]
    assert m["transit_time"] > plan.route.length / calm.config["ferry"]["speed_limit"]
    assert m["impulse_force"] > 0 and m["impulse_moment"] > 0


def test_calm_dockings_at_both_quays_agree_by_symmetry(calm):
    # quay B is quay A turned by 180 deg about (30, 0), and so is the route: in calm air the
    # docking at B (1) and the one at A (2) are the same motion
    b, a = calm.details.dockings[1], calm.details.dockings[2]
    for key in ("berthing_duration", "impact_speed", "max_bounce"):
        assert a[key] == pytest.approx(b[key], rel=2e-3, abs=1e-3), key
    la, lb = calm.details.legs
    assert la["transit_time"] == pytest.approx(lb["transit_time"], rel=1e-3)


def test_wind_from_the_south_costs_more_going_south(windy3):
    # legs B -> A sail into the wind: more thrust impulse than A -> B
    ab = [lg["impulse_force"] for lg in windy3.details.legs[0::2]]
    ba = [lg["impulse_force"] for lg in windy3.details.legs[1::2]]
    assert min(ba) > 1.2 * max(ab)


def test_judge_names_the_first_failed_docking(calm):
    loop, rep = calm.loop, calm.details
    saved = loop.physical
    try:
        loop.physical = copy.deepcopy(saved)
        loop.physical["criteria"]["max_bounce"] = 0.05
        ok, kept, first, why = ferry.judge(loop, calm.solution, rep.dockings, rep.legs)
        assert not ok and not kept and first == 1 and "quay B" in why and "0.05" in why
    finally:
        loop.physical = saved
    late = copy.deepcopy(rep.dockings)
    late[1]["unberthing_start"] += 30.0
    ok, kept, first, why = ferry.judge(loop, calm.solution, late, rep.legs)
    assert ok and not kept and first == 1 and "late" in why


def test_per_docking_metrics_against_the_signals(calm):
    rep = calm.details
    S = rep.signals
    d = rep.dockings[1]                       # the arrival at B
    sel = S["k"] == 1
    # berthing time: the first sample of docking 1 in QUAY; the bounce: the largest distance off a wall
    # of B after the first contact at B
    t_q = S["t"][sel & (S["mode"] == 2)][0]
    assert d["berthing_time"] == t_q and d["berthing_duration"] == pytest.approx(t_q - S["t"][sel][0])
    cols = [2, 3]                              # quay B's walls (after A's two)
    at = sel & (S["mode"] <= 2)
    bounce = max(float((-S["penetration"][at & (S["t"] >= S["t"][at & S["in_contact"][:, c]][0]), c]).max())
                 for c in cols)
    assert d["max_bounce"] == pytest.approx(bounce)
    assert calm.metrics["max_bounce"] == max(x["max_bounce"] for x in rep.dockings if x["max_bounce"] is not None)
    # clear time: from the departure until every wall of B is switch_distance away
    assert d["unberthing_start"] == pytest.approx(620.0) and 0 < d["clear_duration"] < 60


def test_tight_headway_breaks_the_schedule():
    r = ferry.run_ferry("ferry_shuttle", {"wind.speed": 0.0, "ferry.round_trips": 1, "ferry.headway": 350.0})
    assert not r.success and r.details.failed_docking == 1 and "late" in r.failure
    assert not r.metrics["schedule_kept"] and r.metrics["max_departure_delay"] > 1.0


def test_docs_carry_the_key_table():
    import pathlib
    doc = (pathlib.Path(__file__).resolve().parents[2] / "docs" / "ferry.md").read_text()
    assert ferry.keys_markdown() in doc         # (its python example runs in tests/test_docs.py)
    assert "docking run ferry_shuttle" in doc and "sim.t_end" in doc


def test_figures_and_animation_render(calm, tmp_path):
    from docking import ferry_plots as fp
    fig = fp.plot_route(calm)
    assert len(fig.axes) == 3 and len([a for a in fig.axes[0].lines if a.get_gid() == "wall"]) == 4
    assert len(fp.plot_route(calm, zoom=False).axes) == 1
    J = fp.jumps_by_block(calm)
    assert sum("ferry" in w for _, _, w in J) == calm.details.signals["counters"]["ferry"][-1] == 4 + 5 + 1
    fp.save(fp.plot_time_domain(calm), tmp_path / "td.png")
    p = fp.animate(calm, tmp_path / "trip.gif", fps=2, speedup=400.0, dpi=30)
    assert p.stat().st_size > 1000


def test_weather_rose_break_speeds():
    from docking import ferry_plots as fp
    row = lambda d, v, s, ok: {"direction": d, "speed": v, "seed": s, "success": ok, "schedule_kept": ok,  # noqa: E731
                               "failed_docking": None if ok else 1, "failure": None if ok else "docking 1 (quay B): x"}
    rows = [row(0, 2, 0, True), row(0, 3, 0, True), row(0, 3, 1, False), row(0, 4, 0, True),
            row(90, 2, 0, False), row(90, 3, 0, True)]
    assert fp.break_speeds(rows) == {0: (2, 3), 90: (0.0, 2)}
    assert len(fp.plot_weather_rose(rows).axes) == 1


@settings(max_examples=4, deadline=None)
@given(method=st.sampled_from(["UNB1", "UNB2"]), speed=st.floats(0.0, 3.5), direction=st.floats(0.0, 359.0),
       quay_time=st.floats(20.0, 100.0), headway=st.floats(300.0, 520.0))
def test_the_whole_trip_keeps_the_stated_mode_order_whatever_the_weather(method, speed, direction, quay_time,
                                                                        headway):
    # success or not (tight headways break the schedule), the modes run in the stated order
    r = ferry.run_ferry("ferry_shuttle", {"ferry.round_trips": 1, "unberthing.method": method,
                                          "wind.speed": speed, "wind.direction_from": direction,
                                          "ferry.min_quay_time": quay_time, "ferry.headway": headway})
    S = r.details.signals
    assert ferry.check_mode_order(S["k"], S["mode"], r.details.plan.n_dockings) is None
    # every supervisor jump is one phase step: as many ferry jumps as phase changes
    ph = S["k"] * 5 + S["mode"]
    assert S["counters"]["ferry"][-1] == ph[-1] - ph[0]
    assert r.details.schedule_kept == (r.failure is None) == r.success


def test_cli_runs_the_ferry_through_the_contract(capsys, tmp_path):
    import json
    from docking.cli import main
    one = ["--set", "wind.speed=0", "--set", "ferry.round_trips=1"]
    assert main(["list"]) == 0
    assert any(line.split()[0] == "ferry_shuttle" for line in capsys.readouterr().out.splitlines())
    assert main(["run", "ferry_shuttle", *one, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert {"scenario", "success", "termination", "modes", "jumps", "metrics", "wall_time_s", "config"} <= set(data)
    assert {"dockings", "legs", "schedule_kept", "criteria_met", "failed_docking", "timetable_end"} <= set(data)
    assert data["success"] and data["schedule_kept"] and data["timetable_end"] == 1140.0
    assert [d["quay"] for d in data["dockings"]] == ["A", "B", "A"] and len(data["legs"]) == 2
    assert {"berthing_time", "impact_speed", "max_bounce", "clear_duration"} <= set(data["dockings"][1])
    assert {"transit_time", "cross_track_max", "impulse_force"} <= set(data["legs"][0])
    assert data["metrics"]["schedule_kept"] is True and data["config"]["control"]["controller"] == "ferry"
    png = tmp_path / "route.png"
    assert main(["run", "ferry_shuttle", *one, "--check", "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("ferry_shuttle: SUCCESS") and "#1 B  berthed" in out and "leg 1 B->A" in out
    assert "trip: 1 round trips, 3 dockings: schedule kept" in out and png.stat().st_size > 50_000
    # the schedule breaks (a headway shorter than a crossing): --check exits 1, without it 0
    late = [*one, "--set", "ferry.headway=350"]
    assert main(["run", "ferry_shuttle", *late, "--check"]) == 1
    out = capsys.readouterr().out
    assert "FAILED (schedule)" in out and "departed" in out and "late" in out
    assert main(["run", "ferry_shuttle", "--set", "sim.t_end=1000", "--check"]) == 2
    assert "sim.t_end: must be >= the ferry's timetable end" in capsys.readouterr().err


def test_weather_campaign_runs_through_the_public_campaign_api(tmp_path):
    from docking import ferry_plots as fp
    from docking.campaign import load_results
    db = tmp_path / "w.db"
    rows = fp.weather_campaign([2.7], [180.0], seeds=(0,), db=db, gusts=False, workers=0)
    assert len(rows) == 1 and rows[0]["schedule_kept"] and rows[0]["success"] and rows[0]["termination"] == "T_END"
    (r,) = load_results(db)
    assert r["params"]["ferry.round_trips"] == 1 and r["metrics"]["max_bounce"] <= 0.15
    again = fp.weather_campaign([2.7], [180.0], seeds=(0,), db=db, gusts=False, workers=0)
    assert again == rows                     # resumed from the database: nothing run twice
