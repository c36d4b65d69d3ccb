"""unberthing.turn (docs/hull-contact.md): the set-point heading turns to mission.final's at
departure (the thesis) or once every wall is cleared by unberthing.switch_distance (when_clear)."""

import math

import numpy as np
import pytest

import docking
from docking import scenario
from docking.controllers import sw2_guard
from docking.errors import ConfigError


def _setpoint_heading(res):
    loop = res.loop
    return np.asarray(res.solution.x)[:, loop.index("ctrl.rpsi")]


@pytest.fixture(scope="module")
def hull_runs():
    base = {"quay.model": "hull"}
    return {turn: docking.run("s1_unb1_reset01", {**base, "unberthing.turn": turn})
            for turn in ("at_departure", "when_clear")}


def test_the_thesis_turn_at_departure_swings_a_hull_onto_the_quay(hull_runs):
    # the thesis's set-point turns to the final heading (180 deg) at the corner berth: the hull's
    # quarter drags along the north wall and the unberthing aborts on the slide rule
    r = hull_runs["at_departure"]
    assert not r.success and r.failed_criterion == "aborted" and r.metrics["abort_cause"] == "slide"
    psi_r = _setpoint_heading(r)
    t = np.asarray(r.solution.t)
    dep = r.metrics["unberthing_start"]
    assert psi_r[t > dep + 1e-9][0] == pytest.approx(math.pi)


def test_when_clear_turns_once_every_wall_is_cleared_and_the_hull_leaves(hull_runs):
    r = hull_runs["when_clear"]
    assert r.success, r.failure
    loop = r.loop
    t, x = np.asarray(r.solution.t), np.asarray(r.solution.x)
    psi_r = _setpoint_heading(r)
    dep = r.metrics["unberthing_start"]
    after = t > dep + 1e-9
    # the heading of the departure first (the reset target keeps the pose's heading), then the turn
    assert abs(psi_r[after][0] - math.pi / 2) < 0.01
    k = np.nonzero(after & (psi_r == math.pi))[0][0]          # first sample after the turn
    assert np.all(psi_r[k:] == math.pi)                        # turned once, and never back
    # at the turn the hull is switch_distance clear of every wall (to the event tolerance)
    ctrl = loop.controller
    pose = [x[k, loop.index(f"plant.{n}")] for n in ("N", "E", "psi")]
    assert sw2_guard(pose, ctrl.walls_at(pose[2]), ctrl.d_switch) == pytest.approx(0.0, abs=1e-6)
    # and the final heading is reached by the end
    assert r.metrics["final_heading_error"] < 0.01


def test_turn_is_a_checked_choice_and_the_default_is_the_thesis():
    assert scenario.load("s2_unb2_sw1")["unberthing"]["turn"] == "at_departure"
    with pytest.raises(ConfigError, match="unberthing.turn"):
        scenario.load("s2_unb2_sw1", {"unberthing.turn": "sideways"})


def test_when_clear_with_the_point_vessel_turns_after_the_sw1_hand_over_and_still_succeeds():
    # SW1 hands over to DP when any wall is cleared, the turn waits for every wall
    r = docking.run("s2_unb2_sw1", {"unberthing.turn": "when_clear"})
    assert r.success, r.failure
    t, psi_r = np.asarray(r.solution.t), _setpoint_heading(r)
    t_turn = t[np.nonzero((t > r.metrics["unberthing_start"]) & (psi_r == math.pi))[0][0]]
    assert r.metrics["handover_time"] < t_turn < r.metrics["clear_time"] + 1.0


def test_the_envelopes_departure_prefix_keeps_the_verdicts_of_both_turns():
    # runs that differ only in unberthing.* keys share the quay phase up to the departure, where
    # the turn setting first acts: the branched runs must give the full runs' verdicts
    from docking.envelope import fast
    from docking.envelope.methods import parse_methods
    from docking.envelope.operations import OPERATIONS
    from tests.docking.envelope_points import point_overrides

    judged = OPERATIONS["unberthing"].judged
    fast._CACHE.clear()
    before = fast.STATS["from_departure"]
    for m in parse_methods("UNB1:0.5,UNB2:SW1"):
        for speed, direction in ((3.0, 120.0), (4.5, 90.0)):
            for turn in ("at_departure", "when_clear"):
                p = {"wind.speed": speed, "wind.direction_from": direction, "quay.model": "hull",
                     "unberthing.turn": turn, **m.overrides}
                ov = point_overrides("s2_unb1_reset05", point=p, operation="unberthing")
                full, lev = docking.run("s2_unb1_reset05", ov), fast.run("s2_unb1_reset05", ov, judged=judged)
                assert (lev.success, lev.failed_criterion) == (full.success, full.failed_criterion), p
                assert lev.metrics["unberthing_start"] == full.metrics["unberthing_start"], p
    assert fast.STATS["from_departure"] > before        # the levers were used
