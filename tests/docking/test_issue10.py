"""Issue 10, the controller half: thesis-literal bias, holding, safe abort, metrics that cannot miss."""

import math

import numpy as np
import pytest

from docking import controllers as C
from docking.api import run
from docking.closed_loop import build
from docking.scenario import load
from tests.internal.runs import case


def ctrl_state(res, name):
    return np.asarray(res.solution.x)[:, res.loop.index(f"ctrl.{name}")]


# -- 1. thesis-literal bias ------------------------------------------------------------------------
def test_thesis_bias_is_ten_percent_of_the_thrust_towards_each_wall():
    walls = [((3.0, 5.0), 0.0), ((3.0, 5.0), math.pi / 2)]
    assert C.thesis_bias((10.0, 10.0, 12.0), walls, math.pi / 2) == pytest.approx((1.0, 1.0))
    # wall 0 (north) lies abeam at heading 90 deg: the sway limit counts; wall 1 (east) ahead: surge
    assert C.thesis_bias((20.0, 8.0, 12.0), walls, math.pi / 2) == pytest.approx((0.8, 2.0))
    # a wall at 45 deg off the bow: the box limit along the diagonal, min(X/cos, Y/sin)
    assert C.thesis_bias((10.0, 10.0, 1.0), [((0, 0), math.pi / 4)], 0.0)[0] == pytest.approx(math.sqrt(2.0))


def test_bias_scales_with_the_vessel():
    cs3 = build(load("s1_unb1_reset05")).controller.berthing.b_max
    big = build(load("s1_unb1_reset05", {"scale": 30.0})).controller     # the cs3 at full size
    assert cs3 == pytest.approx((1.0, 1.0))
    tm = big.tau_max
    assert big.berthing.b_max == pytest.approx((0.1 * tm[1], 0.1 * tm[0]))
    assert big.berthing.b_max == pytest.approx((30.0 ** 3, 30.0 ** 3))  # a force: lambda^3, not 1 N


def test_bias_clock_starts_at_arrival_at_the_quay():
    res = case("s1_unb1_reset05")
    m = res.metrics
    t, tb, aq = res.signals["t"], ctrl_state(res, "t_bias"), ctrl_state(res, "at_quay")
    # "at the quay": the first time the measured position is at a wall, the plant's first contact
    k = np.flatnonzero(aq > 0.5)[0]
    assert t[k] == pytest.approx(m["first_contact_time"], abs=1e-3)
    assert np.all(tb[t < m["first_contact_time"]] == 0.0)
    dep = m["unberthing_start"]
    sup = res.signals["sup"]
    assert tb[sup == 2][-1] == pytest.approx(dep - t[k], abs=1e-6)
    # the earlier clock (ours, kept as an option) starts at the berthing switch
    sw = run("s1_unb1_reset05", {"berthing.bias_clock": "switch", "sim.t_end": 240.0})
    tb2 = ctrl_state(sw, "t_bias")
    assert tb2[sw.signals["sup"] == 2][-1] == pytest.approx(dep - m["berthing_time"], abs=1e-6)
    # the literal clock berths softer: the issue's 0.054 m/s and 13.9 cm were the early clock's
    assert m["impact_speed"] < 0.025 and m["max_bounce"] < 0.03
    assert sw.metrics["impact_speed"] > 2 * m["impact_speed"]


# -- 2. holding, hold_lost, reset from the actual pose, UNB2 keeps the compensation ----------------
def test_berthed_vessel_holds_offshore_wind_up_to_the_thrust_limit():
    # wind from the north blows the berthed vessel off the north wall; 1 N (the bias) needs 2.77 m/s,
    # the thrusters' 10 N hold it up to 3 x 2.77 = 8.3 m/s (loads ~ U^2, docs/envelopes.md)
    o = {"wind.direction_from": 0.0, "sim.t_end": 233.0}
    held = run("s2_unb1_reset05", {**o, "wind.speed": 6.0})
    assert held.metrics["max_bounce"] < 0.03 and not held.metrics["hold_lost"]
    lit = run("s2_unb1_reset05", {**o, "wind.speed": 6.0, "berthing.hold": False})
    assert lit.metrics["max_bounce"] > 0.15                   # the constant force (4.3) does not hold
    lost = run("s2_unb1_reset05", {**o, "wind.speed": 9.5})
    assert lost.metrics["hold_lost"]
    assert 180.0 < lost.metrics["hold_lost_time"] < 185.0       # the thrust saturates after the onset (180 s)
    assert lost.metrics["max_bounce"] > 0.15 and not lost.success


def test_reset_target_from_the_actual_pose():
    res = run("s2_unb1_reset05", {"wind.speed": 6.0, "wind.direction_from": 0.0, "berthing.hold": False,
                                  "sim.t_end": 234.0})
    k = np.searchsorted(res.signals["t"], res.metrics["unberthing_start"], side="right") - 1
    N, E = res.signals["N"][k], res.signals["E"][k]
    assert 3.0 - N > 0.5                                      # blown off the north wall before departure
    x = np.asarray(res.solution.x)[k]
    ref = x[res.loop.index("ctrl.Nd")], x[res.loop.index("ctrl.Ed")]
    assert ref[0] == pytest.approx(N - 0.5, abs=1e-9) and ref[1] == pytest.approx(E - 0.5, abs=1e-9)
    fixed = run("s2_unb1_reset05", {"wind.speed": 6.0, "wind.direction_from": 0.0, "berthing.hold": False,
                                    "unberthing.reset_from": "quay", "sim.t_end": 234.0})
    x = np.asarray(fixed.solution.x)[k]
    assert x[fixed.loop.index("ctrl.Nd")] == pytest.approx(2.5, abs=1e-6)


def test_unb2_keeps_the_compensation_frozen_at_berthing():
    ok = run("s2_unb2_sw2_ff", {"wind.onset": 0.0})
    assert ok.success and not ok.metrics["aborted"]
    assert ok.metrics["slide_distance"] < 1.0
    lit = run("s2_unb2_sw2_ff", {"wind.onset": 0.0, "unberthing.keep_compensation": False,
                                 "abort.enabled": False})
    assert not lit.success                                    # (4.8) literal: dragged along the quay
    E = lit.signals["E"][lit.signals["t"] > lit.metrics["unberthing_start"]]
    assert E.min() < 5.0 - 3.0


# -- 3. safe abort ---------------------------------------------------------------------------------
REPRODUCTIONS = [("s2_unb2_sw2_ff", {"wind.onset": 0.0}),
                 ("s2_unb1_reset05", {"wind.speed": 5.0, "wind.direction_from": 0.0}),
                 ("s2_unb2_sw2", {"wind.direction_from": 270.0})]


@pytest.mark.parametrize("name, overrides", REPRODUCTIONS)
def test_issue_reproductions_end_clear_or_aborted(name, overrides):
    res = run(name, overrides)
    m = res.metrics
    assert str(res.solution.termination) == "T_END"
    assert res.success or m["aborted"], res.failure
    assert m["slide_distance"] < 1.0
    if m["recontact"]:
        assert m["recontact_speed"] < m["first_impact_speed"]
    if m["aborted"]:
        # the safe mode holds the vessel off the quay: at the end at least 0.9 x standoff from every wall
        assert res.failed_criterion == "aborted"
        assert res.modes[-1]["name"] == "abort" and res.modes[-1]["sup"] == len(res.mode_names)
        assert np.all(-res.signals["penetration"][-1] > 0.9 * res.config["abort"]["standoff"])


def test_abort_causes_and_the_safe_mode_last():
    res = run("s2_unb2_sw2", {"wind.direction_from": 270.0})
    assert res.metrics["aborted"] and res.metrics["abort_cause"] == "slide"
    assert res.mode_names[-1] == "abort" and res.metrics["handover_time"] is None
    sup = res.signals["sup"]
    assert np.all(np.diff(sup) >= 0)
    # not clear in time: a clear_within shorter than the unberthing takes
    slow = run("s1_unb1_noreset", {"abort.clear_within": 10.0})
    assert slow.metrics["abort_cause"] == "not clear"
    assert slow.metrics["abort_time"] == pytest.approx(slow.metrics["unberthing_start"] + 10.0, abs=1e-6)
    # re-contact: a fast approach to the quay after departure (a reset target beyond the quay's far side
    # is not possible, so push the vessel back with an onshore wind and no feed-forward)
    off = run("s2_unb2_sw2", {"abort.enabled": False})
    assert not off.metrics["aborted"] and off.failed_criterion == "clear_within"


def test_the_safe_mode_set_point_is_the_reset_target_off_the_walls_within_the_standoff():
    from docking.supervisor import _standoff_point
    walls = C.prepare_walls([((3.0, 5.0), 0.0), ((3.0, 5.0), math.pi / 2)])
    # within the standoff of both walls: the point at the standoff from both, the heading kept
    ul = [2.7, 4.6, 1.5]
    assert _standoff_point(ul, walls, 1.0) == C.reset_target(ul, walls, 1.0)
    assert _standoff_point(ul, walls, 1.0) == pytest.approx((2.0, 4.0, 1.5), abs=1e-12)
    # within it of the north wall only: only that wall counts (E kept)
    assert _standoff_point([2.7, 1.0, 1.5], walls, 1.0) == C.reset_target([2.7, 1.0, 1.5], walls[:1], 1.0)
    assert _standoff_point([2.7, 1.0, 1.5], walls, 1.0) == pytest.approx((2.0, 1.0, 1.5), abs=1e-12)
    # farther than the standoff from every wall: the pose itself
    assert _standoff_point([1.0, 1.0, 0.3], walls, 1.0) == (1.0, 1.0, 0.3)


# -- 4. metrics that cannot miss -------------------------------------------------------------------
def test_rigid_and_step_models_report_the_same_impact_speed():
    o = {"berthing.bias_clock": "switch", "sim.t_end": 200.0}
    step = run("s1_unb1_reset05", o).metrics
    rigid = run("s1_unb1_reset05", {**o, "quay.model": "rigid"}).metrics
    assert rigid["impact_speed"] == pytest.approx(step["impact_speed"], rel=0.05)
    assert rigid["impact_speed"] > 0.05                       # was 0.006 m/s: the impacts were missed
    d = run("s1_unb1_reset05", {"sim.t_end": 200.0}).metrics
    r = run("s1_unb1_reset05", {"sim.t_end": 200.0, "quay.model": "rigid"}).metrics
    assert r["first_impact_speed"] == pytest.approx(d["first_impact_speed"], rel=0.05)


def test_penetration_from_the_dense_output_and_energy_at_full_scale():
    res = case("s1_unb1_reset05")
    m = res.metrics
    assert m["max_penetration"] >= res.signals["penetration"].max()
    assert m["max_penetration"] > 1e-5                        # the step model's spring, not 2e-7 m
    F = 30.0                                                  # cs3 is a 1:30 model
    m22 = res.loop.vessel.M[1][1]
    assert m["impact_speed_full_scale"] == pytest.approx(m["impact_speed"] * math.sqrt(F))
    assert m["berthing_energy_full_scale"] == pytest.approx(0.5 * m22 * m["impact_speed"] ** 2 * F ** 4)
    assert m["pianc_berthing_speed"] == 0.15
    assert m["impact_speed_full_scale"] < m["pianc_berthing_speed"]
    fender = run("s1_unb1_reset05", {"quay.model": "fender", "sim.t_end": 200.0}).metrics
    assert fender["berthing_energy_full_scale"] < fender["fender_rated_energy_full_scale"]


def test_slide_distance_counts_the_drag_along_the_quay():
    lit = run("s2_unb2_sw2", {"abort.enabled": False})
    ok = case("s2_unb2_sw2_ff")
    assert lit.metrics["slide_distance"] > 1.0 > ok.metrics["slide_distance"]
    # the slide into the berth is counted apart, before departure
    assert 0.0 < ok.metrics["berthing_slide_distance"] < 0.5


# -- 5. the current in the feed-forward ------------------------------------------------------------
def test_current_load_estimate_matches_the_plant():
    loop = build(load("s1_unb1_reset05", {"current.speed": 0.05, "current.direction_to": 0.0}))
    est = loop.controller.env_load
    assert est is not None
    ul = [1.0, 2.0, math.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    X, Y, N = est(ul)
    # a current to the north on a vessel heading east at rest pushes it to port (-Y), no surge
    assert Y < 0.0 and abs(X) < 1e-9 * abs(Y)
    assert build(load("s1_unb1_reset05")).controller.env_load is None


def test_current_in_the_estimate_lets_unb2_leave_against_it():
    # a current onto the north wall: UNB2 (keeping the compensation of the load at berthing) counters it
    # only if the estimate carries the current; without it the vessel slides along the quay and aborts
    from docking import metrics
    o = {"current.speed": 0.05, "current.direction_to": 0.0, "wind.speed": 0.0}
    out = {}
    for use in (True, False):
        loop = build(load("s2_unb2_sw2_ff", o))
        if not use:
            loop.controller.env_load = None
        out[use] = metrics.compute(loop, loop.solve())
    assert not out[True]["aborted"] and out[True]["clear_duration"] < 30.0
    assert out[False]["aborted"] and out[False]["abort_cause"] == "slide"
