"""The envelope's speed levers (settled stop, shared prefix) give the verdicts of full runs.

A seeded subset of envelope points (speed, direction, method, gusts) is run twice: plainly
(``docking.run``, to ``sim.t_end``) and with both levers (``docking.envelope.fast.run``).
Verdicts (success and failed criterion) and switch times must be identical: a branched run
repeats the full run's solver steps (its prefix ends at one of them).
"""

import numpy as np
import pytest

import docking
from docking.envelope import fast
from docking.envelope.methods import parse_methods
from docking.envelope.operations import OPERATIONS
from docking.errors import ConfigError
from docking.settle import settled_stop
from tests.docking.envelope_points import point_overrides

BASE = "s2_unb1_reset05"
#: s: a branched run continues its prefix from a natural step end of the full run with the step
#: size the full run takes next, so it repeats the full run's steps: switch times are equal (0 s)


def _points(n=20, seed=12):
    rng = np.random.default_rng(seed)
    meths = parse_methods("UNB1:0.5,UNB2:SW1")
    out = []
    for k in range(n):
        m = meths[k % len(meths)]
        ov = {"wind.speed": round(float(rng.uniform(0.0, 6.0)), 3),
              "wind.direction_from": float(10 * rng.integers(0, 36)), **m.overrides}
        if k % 5 == 4:
            ov.update({"wind.spectrum": "norsok", "wind.seed": int(rng.integers(0, 100))})
        out.append(ov)
    return out


@pytest.mark.parametrize("operation", ["unberthing"])
def test_levers_keep_verdicts(operation):
    judged = OPERATIONS[operation].judged
    fast._CACHE.clear()
    before = dict(fast.STATS)
    n_fail = n_stopped = 0
    for p in _points():
        ov = point_overrides(BASE, point=p, operation=operation)
        full = docking.run(BASE, ov)
        lev = fast.run(BASE, ov, judged=judged)
        assert (lev.success, lev.failed_criterion) == (full.success, full.failed_criterion), p
        assert lev.metrics["berthing_time"] == full.metrics["berthing_time"]
        for key in ("unberthing_start", "clear_time", "handover_time"):
            a, b = full.metrics[key], lev.metrics[key]
            if a is None or b is None:
                # a stopped run may end before a later switch of the full run
                assert b is None and str(lev.solution.termination) == "STOPPED" or a == b, (p, key)
            else:
                assert a == b, (p, key, a, b)
        n_fail += not full.success
        n_stopped += str(lev.solution.termination) == "STOPPED"
    # runs branch from a prefix; one whose branch cannot be taken or ends in a numerical failure falls
    # back to a full run by design (the verdicts above are checked either way): most must branch
    assert fast.STATS["branched"] - before["branched"] >= 18
    assert (fast.STATS["branched"] - before["branched"]) + (fast.STATS["full"] - before["full"]) == 20
    assert fast.STATS["prefixes"] - before["prefixes"] <= 2 * 2   # one per method (x gust on/off)
    assert n_fail >= 3 and n_stopped >= 1                        # the subset exercises failures and stops


def test_holding_settles_at_departure():
    ov = point_overrides(BASE, point={"wind.speed": 2.0, "wind.direction_from": 90.0}, operation="holding")
    full = docking.run(BASE, ov)
    res = docking.run(BASE, ov, stop_when=("settled", OPERATIONS["holding"].judged))
    assert str(res.solution.termination) == "STOPPED"
    # holding judges nothing after departure: the run stops at the first sample after it
    assert res.solution.t_final == pytest.approx(full.metrics["unberthing_start"], abs=1.0)
    from docking.envelope.operations import _op_verdict
    rows = [{"status": "ok", "result": r.to_json()} for r in (full, res)]
    assert _op_verdict(rows[0], OPERATIONS["holding"].judged)[0] == _op_verdict(rows[1], OPERATIONS["holding"].judged)[0]


def test_join_is_the_full_arc():
    import hybrid
    from hybrid.examples import bouncing_ball
    H = bouncing_ball.system()
    full = hybrid.solve(H, [1.0, 0.0], (0.0, 2.0), rtol=1e-10, atol=1e-12)
    a = hybrid.solve(H, [1.0, 0.0], (0.0, 0.7), rtol=1e-10, atol=1e-12)
    b = hybrid.solve(H, a, 2.0, rtol=1e-10, atol=1e-12)
    s = fast.join(a, b)
    assert s.jump_count == full.jump_count and s.t_final == 2.0
    np.testing.assert_allclose(s.jump_times, full.jump_times, rtol=1e-9)
    seam = s.segment(a.j_final)
    assert seam.t[0] < 0.7 < seam.t[-1]
    np.testing.assert_allclose(seam(0.69), a.segment(a.j_final)(0.69), rtol=1e-12)
    with pytest.raises(ValueError, match="must start"):
        fast.join(b, a)


def test_prefix_check_rejects_a_loop_that_differs_before_the_onset():
    from docking import closed_loop, scenario
    cfg = scenario.load(BASE, {})
    other = scenario.load(BASE, {"control.dp_omega": 0.25})
    lp = closed_loop.build(cfg)
    pre = docking.run(BASE, {"sim.t_end": 50.0}).solution
    assert fast._same_before(lp, closed_loop.build(scenario.load(BASE, {"wind.speed": 4.0})), pre)
    assert not fast._same_before(lp, closed_loop.build(other), pre)


def test_stop_when_checked():
    with pytest.raises(ConfigError, match="stop_when"):
        docking.run(BASE, {"sim.t_end": 1.0}, stop_when="early")
    with pytest.raises(ConfigError, match="stop_when"):
        docking.run(BASE, {"sim.t_end": 1.0}, stop_when=("settled", ["speed"]))
    loop = docking.run(BASE, {"sim.t_end": 1.0}).loop
    with pytest.raises(ValueError, match="judged"):
        settled_stop(loop, ["speed"])


def _method_runs(wind, labels=("UNB1:0.5", "UNB1:adaptive", "UNB2:SW1", "UNB2:SW1:ff")):
    return [point_overrides(BASE, m, wind) for m in parse_methods(",".join(labels))]


@pytest.mark.parametrize("wind", [{"wind.speed": 3.0, "wind.direction_from": 120.0},
                                  {"wind.speed": 5.0, "wind.direction_from": 270.0},
                                  {"wind.speed": 2.0, "wind.direction_from": 30.0, "wind.spectrum": "norsok",
                                   "wind.seed": 3}])
def test_methods_of_one_wind_point_share_the_departure_prefix(wind):
    judged = OPERATIONS["unberthing"].judged
    fast._DEP_CACHE.clear()
    before = dict(fast.STATS)
    runs = _method_runs(wind)
    for ov in runs:
        full = docking.run(BASE, ov)
        lev = fast.run(BASE, ov, judged=judged)
        assert (lev.success, lev.failed_criterion) == (full.success, full.failed_criterion), ov
        assert lev.metrics["unberthing_start"] == full.metrics["unberthing_start"]
        # the same solver steps as the full run, bit for bit, up to where the settled stop ended it
        n = len(lev.solution.t)
        assert np.array_equal(lev.solution.t, full.solution.t[:n])
        assert np.array_equal(lev.solution.x, full.solution.x[:n])
        for key in ("clear_time", "handover_time"):
            a, b = full.metrics[key], lev.metrics[key]
            assert (a is None) == (b is None) or str(lev.solution.termination) == "STOPPED", (ov, key)
            if a is not None and b is not None:
                assert a == b, (ov, key, a, b)
    # the quay phase under this wind was simulated once; every method continued from it
    assert fast.STATS["departures"] - before["departures"] == 1
    assert fast.STATS["from_departure"] - before["from_departure"] == len(runs)


def test_departure_prefix_refused_where_the_quay_phase_differs():
    from docking import closed_loop, scenario
    runs = _method_runs({"wind.speed": 3.0, "wind.direction_from": 120.0}, ("UNB1:0.5", "UNB2:SW1"))
    cfg = scenario.load(BASE, runs[0])
    loop = closed_loop.build(cfg)
    hit = fast._prefix(BASE, runs[0], cfg, fast._branch_time(cfg["wind"]["onset"], cfg["sim"]))
    fast._DEP_CACHE.clear()
    dep = fast._departure_prefix(BASE, runs[0], hit, loop, 400.0)
    assert isinstance(dep, fast._Prefix) and dep.loop is loop
    mid = dep.sol
    t_dep = docking.run(BASE, runs[0]).metrics["unberthing_start"]
    # it ends at a step end at least max_step + BRANCH_BEFORE before the departure, at most BRANCH_BEFORE
    assert mid is not None and fast._branch_time(t_dep, cfg["sim"]) <= mid.t_final <= t_dep - fast.BRANCH_BEFORE
    other = closed_loop.build(scenario.load(BASE, runs[1]))
    assert fast._departure_prefix(BASE, runs[1], hit, other, 400.0) is dep        # the same quay phase
    other.controller.hold = False       # holds differently at the quay: must not continue from it
    assert fast._departure_prefix(BASE, runs[1], hit, other, 400.0) is None


def test_a_branched_run_that_fails_numerically_is_the_full_run():
    # UNB1:0.5 from 130 deg at 5.625 m/s ends ZENO at the quay (corner contacts accumulate, 206.4 s)
    # in the step model without its corner rule (docking/contact/step.py; quay.corner_hold = 1
    # switches it off): the branched run, kept as it is, ends the same way at the same instant,
    # state for state
    fast._CACHE.clear()
    fast._DEP_CACHE.clear()
    judged = OPERATIONS["unberthing"].judged
    (ov,) = _method_runs({"wind.speed": 5.625, "wind.direction_from": 130.0, "quay.corner_hold": 1.0},
                         ("UNB1:0.5",))
    full = docking.run(BASE, ov)
    before = dict(fast.STATS)
    lev = fast.run(BASE, ov, judged=judged)
    assert fast.STATS["branched"] - before["branched"] == 1 and fast.STATS["full"] == before["full"]
    assert str(full.solution.termination) == "ZENO" and str(lev.solution.termination) == "ZENO"
    assert (lev.success, lev.failed_criterion) == (full.success, full.failed_criterion) == (False, "termination")
    assert np.array_equal(lev.solution.t, full.solution.t) and np.array_equal(lev.solution.x, full.solution.x)
    fast._CACHE.clear()                 # no prefix of the plain model is reused after the test
    fast._DEP_CACHE.clear()


def test_a_rule_deciding_inside_the_departure_prefix_sends_the_run_back_to_the_first_level(monkeypatch):
    # no criterion of the thesis operations is decided at the quay, so make the rule "decide" on
    # the departure prefix's samples: the run must continue from the first level, from the rule's
    # state after the prefix, and still be the full run
    judged = OPERATIONS["unberthing"].judged
    (ov,) = _method_runs({"wind.speed": 3.0, "wind.direction_from": 120.0}, ("UNB1:0.5",))
    full = docking.run(BASE, ov)
    fast._DEP_CACHE.clear()
    feed = fast._feed
    seen = []

    def feed_deciding_on_the_quay_phase(rule, sol):
        if sol.t[0] > 100.0:            # the departure prefix (the first level starts at t = 0)
            seen.append(sol.t[0])
            for k in range(len(sol.t) // 2):        # changes the rule's state, then "decides"
                rule(sol.x[k], float(sol.t[k]), int(sol.j[k]))
            return True
        return feed(rule, sol)
    monkeypatch.setattr(fast, "_feed", feed_deciding_on_the_quay_phase)
    before = dict(fast.STATS)
    lev = fast.run(BASE, ov, judged=judged)
    assert seen and fast.STATS["from_departure"] == before["from_departure"]
    assert (lev.success, lev.failed_criterion) == (full.success, full.failed_criterion)
    n = len(lev.solution.t)
    assert np.array_equal(lev.solution.t, full.solution.t[:n]) and np.array_equal(lev.solution.x, full.solution.x[:n])


def test_an_aborted_unberthing_stops_at_the_abort():
    # UNB2:SW1 in onshore wind from 270 deg at 5 m/s aborts after the departure: the verdict is
    # "aborted" whatever follows (metrics.evaluate), so the settled run ends at the abort jump
    judged = OPERATIONS["unberthing"].judged
    (ov,) = _method_runs({"wind.speed": 5.0, "wind.direction_from": 270.0}, ("UNB2:SW1",))
    full = docking.run(BASE, ov)
    lev = fast.run(BASE, ov, judged=judged)
    assert full.failed_criterion == lev.failed_criterion == "aborted" and not lev.success
    assert str(lev.solution.termination) == "STOPPED"
    assert lev.solution.t_final == full.metrics["abort_time"] == lev.metrics["abort_time"]
    assert lev.metrics["abort_cause"] == full.metrics["abort_cause"]
    n = len(lev.solution.t)
    assert n < len(full.solution.t) and np.array_equal(lev.solution.x, full.solution.x[:n])


def test_criteria_list_is_evaluate_s_order():
    # one list of the criteria (docking.metrics.CRITERIA), read by the settled stop, the run API's
    # stop_when check and the envelope's operations: it must be what evaluate reports, in its order
    import inspect
    import re

    from docking import metrics, settle
    from docking.envelope import operations
    src = inspect.getsource(metrics.evaluate) + inspect.getsource(metrics._final_checks)
    named = list(dict.fromkeys(re.findall(r'return False, "(\w+)"', src)))
    assert tuple(named) == metrics.CRITERIA
    assert settle.CRITERIA is metrics.CRITERIA is operations.CRITERIA
    for op in OPERATIONS.values():
        assert set(op.judged) <= set(metrics.CRITERIA)
        assert list(op.judged) == [c for c in metrics.CRITERIA if c in op.judged]      # in evaluate's order


@pytest.mark.parametrize("operation,ok", [("holding", True), ("berthing", True), ("unberthing", False),
                                          ("mission", False)])
def test_an_abort_after_departure_fails_only_the_operations_that_judge_it(operation, ok):
    # s2_unb2_sw2 (thesis) aborts its unberthing: holding and berthing end at departure and succeed,
    # unberthing and mission fail "aborted"; full and settled runs agree (they did not for holding
    # while "aborted" counted as a failure for every operation: the settled run stopped at departure)
    from docking.envelope.operations import _op_verdict
    base = "s2_unb2_sw2"
    judged = OPERATIONS[operation].judged
    ov = point_overrides(base, operation=operation)
    full = docking.run(base, ov)
    lev = fast.run(base, ov, judged=judged)
    if operation != "berthing":                       # berthing blows from t = 0: no abort then
        assert full.failed_criterion == "aborted"
    verdicts = [_op_verdict({"status": "ok", "result": r.to_json()}, judged)[:2] for r in (full, lev)]
    assert verdicts[0] == verdicts[1] == ((True, None) if ok else (False, "aborted"))
