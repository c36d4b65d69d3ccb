"""The envelope fast path's caches give exactly what they replace (docking/envelope/fast.py,
docking/closed_loop.py ``signals``, the one-time path of hybrid.solution.FlowSegment that
docking/metrics.py evaluates the flows by, docking/settle.py state).

Each cache is checked bit for bit against the uncached computation, and each has a case where
it must not be used.
"""

import numpy as np
import pytest

import hybrid
from docking import closed_loop, metrics, scenario
from docking.api import _stop_rule
from docking.envelope import fast
from docking.envelope.operations import OPERATIONS, operation_overrides
from docking.settle import settled_stop
from docking.supervisor import DockingController

BASE = "s2_unb1_reset05"
#: s: the runs end this long after the wind onset (the prefix is the bulk of the run)
AFTER_ONSET = 40.0


def _ov(speed, direction, **extra):
    defaults, forced = operation_overrides("unberthing", BASE)
    return {**defaults, **forced, "wind.speed": speed, "wind.direction_from": direction,
            "sim.t_end": 180.0 + AFTER_ONSET, **extra}


def _same_signals(A, B):
    assert set(A) == set(B)
    for k in A:
        a, b = np.asarray(A[k]), np.asarray(B[k])
        assert a.dtype == b.dtype and a.shape == b.shape, k
        assert np.array_equal(a, b, equal_nan=True), k


def _reference_signals(loop, sol):
    """The per-sample signals as ClosedLoop.signals computed them before the fast path (the
    composite's ``inputs`` for the controller's input, two controller calls per sample)."""
    X = np.asarray(sol.x)
    ps, cs = loop.plant_slice, loop.ctrl_slice
    n, nw = X.shape[0], len(loop.walls)
    out = {k: np.empty((n, 3)) for k in ("tau_c", "tau_pid", "tau_wind", "tau_quay")}
    out["penetration"] = np.empty((n, nw))
    out["in_contact"] = np.zeros((n, nw), dtype=bool)
    for k in range(n):
        x = X[k]
        if isinstance(loop.controller, DockingController):
            u = loop.system.inputs(x)[loop.ctrl_name]
            c, d = loop.controller.command(x[cs].tolist(), np.asarray(u, dtype=float).tolist())
            out["tau_c"][k], out["tau_pid"][k] = c, d
        else:
            out["tau_c"][k] = out["tau_pid"][k] = loop.system.inputs(x)["plant"]
        xp = x[ps].tolist()
        out["tau_wind"][k] = loop.plant.wind_body(xp)
        out["tau_quay"][k] = loop.plant.contact_force(xp)
        for i, o in enumerate(loop.plant.contact(xp)):
            out["penetration"][k, i] = o.penetration
            out["in_contact"][k, i] = o.in_contact
    return out


@pytest.fixture(scope="module")
def branched():
    """Two branched runs of one family (the second reuses the prefix the first made) and a third
    wind on the same prefix, solved by hand."""
    fast._CACHE.clear()
    judged = OPERATIONS["unberthing"].judged
    r1 = fast._branched(BASE, _ov(1.5, 90.0), ("settled", tuple(judged)))
    r2 = fast._branched(BASE, _ov(4.5, 240.0), ("settled", tuple(judged)))
    assert r1 is not None and r2 is not None
    hit = next(iter(fast._CACHE.values()))
    return r1, r2, hit


def test_branched_signals_are_those_of_the_joined_solution(branched):
    r1, r2, hit = branched
    assert hit.signals is not None                       # the prefix's signals were cached ...
    assert hit.loop is not r2.loop and hit.loop.config["wind"]["speed"] != r2.loop.config["wind"]["speed"]
    for r in (r1, r2):                                   # ... and reused by a loop with another wind
        _same_signals(r.signals, r.loop.signals(r.solution))
        m = metrics.compute(r.loop, r.solution, r.loop.signals(r.solution))
        assert repr(m) == repr(r.metrics)


def test_join_signals_is_signals_of_join(branched):
    _, _, hit = branched
    loop = closed_loop.build(scenario.load(BASE, _ov(3.0, 0.0)))
    pre = hit.sol
    rest = hybrid.solve(loop.system, pre, pre.t_final + 30.0, 1000, check=False, **fast._solve_kw(loop))
    assert rest.t.size > 10
    joined = fast.join(pre, rest)
    _same_signals(fast.join_signals(fast._prefix_signals(hit, loop), loop.signals(rest)), loop.signals(joined))
    with pytest.raises(ValueError, match="keys"):
        fast.join_signals({"t": pre.t}, {"t": rest.t, "j": rest.j})


def test_signals_equal_the_per_sample_reference(branched):
    r1, _, _ = branched
    loop, sol = r1.loop, r1.solution
    assert loop._ctrl_input_rows() is not None           # the plant-output path is taken here
    S = loop.signals(sol)
    ref = _reference_signals(loop, sol)
    _same_signals({k: S[k] for k in ref}, ref)
    assert S["in_contact"].any()                          # the samples include contacts


def test_signals_without_the_plant_output_path():
    # the observer feeds the controller: its input is not the plant's output; inputs() is used
    loop = closed_loop.build(scenario.load(BASE, {"control.observer": True}))
    assert loop._ctrl_input_rows() is None
    sol = hybrid.solve(loop.system, loop.x0, (0.0, 20.0), 1000, **fast._solve_kw(loop))
    S = loop.signals(sol)
    ref = _reference_signals(loop, sol)
    _same_signals({k: S[k] for k in ref}, ref)


def test_signals_of_another_controller():
    loop = closed_loop.build(scenario.load(BASE, {"control.controller": "tests.docking.own_controller:TRANSIT"}))
    sol = hybrid.solve(loop.system, loop.x0, (0.0, 10.0), 1000, **fast._solve_kw(loop))
    S = loop.signals(sol)
    ref = _reference_signals(loop, sol)
    _same_signals({k: S[k] for k in ref}, ref)


def test_prefix_products_not_reused_where_they_could_differ(branched):
    _, _, hit = branched
    loop = closed_loop.build(scenario.load(BASE, _ov(3.0, 0.0)))
    assert fast._wind_free_prefix(hit.loop, loop, hit.sol)
    # another scenario apart from the wind (same onset)
    gains = closed_loop.build(scenario.load(BASE, _ov(3.0, 0.0, **{"control.dp_omega": 0.25})))
    assert not fast._wind_free_prefix(hit.loop, gains, hit.sol)
    # another onset
    other = closed_loop.build(scenario.load(BASE, _ov(3.0, 0.0, **{"wind.onset": 100.0})))
    assert not fast._wind_free_prefix(hit.loop, other, hit.sol)
    # samples at or after the onset: the wind differs there
    longer = hybrid.solve(loop.system, hit.sol, 181.0, 1000, check=False, **fast._solve_kw(loop))
    assert not fast._wind_free_prefix(hit.loop, loop, fast.join(hit.sol, longer))
    # a controller that is not the thesis's may read the wind keys
    own = closed_loop.build(scenario.load(BASE, {"control.controller": "tests.docking.own_controller:TRANSIT"}))
    assert not fast._wind_free_prefix(own, own, hit.sol)
    # not reusable: computed afresh with the run's own loop, and nothing is cached
    fresh = fast._Prefix(hit.loop, fast.join(hit.sol, longer))
    S = fast._prefix_signals(fresh, loop)
    assert fresh.signals is None
    _same_signals(S, loop.signals(fresh.sol))


def test_same_before_with_kept_reference(branched):
    _, _, hit = branched
    pre = hit.sol
    ref = fast._values_at(hit.loop.system, pre, fast._check_indices(pre))
    same = closed_loop.build(scenario.load(BASE, _ov(2.0, 30.0)))
    other = closed_loop.build(scenario.load(BASE, _ov(2.0, 30.0, **{"control.dp_omega": 0.25})))
    for loop in (same, other):
        assert fast._same_before(hit.loop, loop, pre, ref) == fast._same_before(hit.loop, loop, pre)
    assert fast._same_before(hit.loop, same, pre, ref)
    assert not fast._same_before(hit.loop, other, pre, ref)


def test_settle_rule_state_copy_is_feeding_the_prefix(branched):
    _, _, hit = branched
    judged = tuple(OPERATIONS["unberthing"].judged)
    pre = hit.sol
    loop = closed_loop.build(scenario.load(BASE, _ov(3.0, 0.0)))
    # on past the departure (~233 s), where the rule's state moves
    rest = hybrid.solve(loop.system, pre, 250.0, 1000, check=False, **fast._solve_kw(loop))
    fed = settled_stop(loop, judged)
    fired_fed = fast._feed(fed, pre)
    copied, fired = fast._prefix_rule(hit, loop, _stop_rule(("settled", judged)))
    assert fired == fired_fed and copied.get_state() == fed.get_state()
    at_prefix = fed.get_state()
    assert (None if judged is None else tuple(sorted(judged))) in hit.rules
    # from there on both rules answer the same on every sample of the continuation
    seq_fed = [fed(rest.x[k], float(rest.t[k]), int(rest.j[k])) for k in range(1, rest.t.size)]
    seq_cp = [copied(rest.x[k], float(rest.t[k]), int(rest.j[k])) for k in range(1, rest.t.size)]
    assert seq_fed == seq_cp and fed.get_state() == copied.get_state()
    assert fed.get_state()["t_dep"] is not None and at_prefix["t_dep"] is None   # the state moved ...
    again, _ = fast._prefix_rule(hit, loop, judged)           # ... not the cached one (a copy was taken)
    assert again.get_state() == at_prefix
    with pytest.raises(ValueError, match="state"):
        copied.set_state({"berthed": True})


def test_settle_rule_not_copied_where_the_prefix_differs(branched):
    _, _, hit = branched
    own = closed_loop.build(scenario.load(BASE, _ov(3.0, 0.0)))
    fresh = fast._Prefix(hit.loop, hit.sol)
    # a prefix loop that is not the thesis loop: the rule is fed, nothing cached
    fresh_other = fast._Prefix(closed_loop.build(scenario.load(BASE, {"control.controller":
                                                                      "tests.docking.own_controller:TRANSIT"})),
                               hit.sol)
    rule, fired = fast._prefix_rule(fresh_other, own, None)
    assert fresh_other.rules == {} and rule is not None
    ref = settled_stop(own, None)
    assert fired == fast._feed(ref, hit.sol) and rule.get_state() == ref.get_state()
    rule2, _ = fast._prefix_rule(fresh, own, None)
    assert None in fresh.rules and rule2.get_state() == ref.get_state()


def test_segment_one_time_path_on_docking_flows(branched):
    """metrics evaluates the flows one time at a time (brentq, samples): FlowSegment's one-time
    path gives the general path's floats on the docking composite's segments."""
    r1, _, _ = branched
    sol = r1.solution
    n = 0
    for seg in sol.segments:
        if seg.dense is None or seg.t.size < 3:
            continue
        assert seg._steps is not None
        ts = np.asarray(seg.t)
        mids = 0.5 * (ts[:-1] + ts[1:])
        for tt in np.concatenate([ts, mids, np.nextafter(ts, np.inf)[:-1], np.nextafter(ts, -np.inf)[1:]]):
            a, b = seg(float(tt)), seg(np.asarray(tt))        # one time; a 0-d array takes the general path
            assert a.dtype == b.dtype and a.tobytes() == b.tobytes()
            n += 1
        with pytest.raises(ValueError, match="outside"):
            seg(float(ts[-1]) + 1.0)
    assert n > 100


def test_signals_reuse_the_rules_contacts(branched):
    _, _, hit = branched
    judged = tuple(OPERATIONS["unberthing"].judged)
    loop = closed_loop.build(scenario.load(BASE, _ov(3.0, 0.0)))
    rule, fired = fast._prefix_rule(hit, loop, judged)
    assert not fired and isinstance(rule.contacts, dict)
    assert settled_stop(loop, judged).contacts is None              # kept only when asked
    rest = hybrid.solve(loop.system, hit.sol, 260.0, 1000, check=False, stop=rule, **fast._solve_kw(loop))
    P = np.asarray(rest.x)[:, loop.plant_slice]
    hits = sum(P[k].tobytes() in rule.contacts for k in range(P.shape[0]))
    assert hits > 10                                                 # after departure the rule saw them
    plain = loop.signals(rest)
    _same_signals(loop.signals(rest, contacts=rule.contacts), plain)
    # the memo is taken for exactly the plant state's bytes ...
    k = next(k for k in range(P.shape[0]) if P[k].tobytes() in rule.contacts)
    other = next(i for i in range(P.shape[0]) if not np.array_equal(plain["penetration"][i], plain["penetration"][k]))
    wrong = {P[k].tobytes(): loop.plant.contact(P[other].tolist())}
    S = loop.signals(rest, contacts=wrong)
    assert np.array_equal(S["penetration"][k], plain["penetration"][other])
    # ... and for nothing else: one ulp off, or -0.0 for 0.0, is another state
    off = P[k].copy()
    off[0] = np.nextafter(off[0], np.inf)
    zero = P[k].copy()
    iz = int(np.flatnonzero(zero == 0.0)[0]) if np.any(zero == 0.0) else None
    bogus = {off.tobytes(): wrong[P[k].tobytes()]}
    if iz is not None:
        zero[iz] = -0.0 if not np.signbit(zero[iz]) else 0.0
        bogus[zero.tobytes()] = wrong[P[k].tobytes()]
    _same_signals(loop.signals(rest, contacts=bogus), plain)


def test_observer_runs_with_another_seed_are_not_branched():
    ov = {"control.observer": True, "sim.t_end": 185.0}
    fast._CACHE.clear()
    assert fast._branched(BASE, {**ov, "wind.seed": 1}, None) is not None     # makes the prefix
    assert fast._branched(BASE, {**ov, "wind.seed": 2}, None) is None         # its noise differs
    assert fast._branched(BASE, {**ov, "wind.seed": 1, "wind.speed": 4.0}, None) is not None
