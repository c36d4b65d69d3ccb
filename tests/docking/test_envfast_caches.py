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
from docking.envelope.operations import OPERATIONS
from docking.settle import settled_stop
from docking.supervisor import DockingController
from tests.docking.envelope_points import point_overrides

BASE = "s2_unb1_reset05"
#: s: the runs end this long after the wind onset (the prefix is the bulk of the run)
AFTER_ONSET = 40.0


def _ov(speed, direction, **extra):
    return point_overrides(BASE, point={"wind.speed": speed, "wind.direction_from": direction,
                                        "sim.t_end": 180.0 + AFTER_ONSET, **extra})


@pytest.fixture
def clean_caches():
    """The module caches of docking.envelope.fast, empty before the test and after it (a failing one too)."""
    fast._CACHE.clear()
    fast._DEP_CACHE.clear()
    yield
    fast._CACHE.clear()
    fast._DEP_CACHE.clear()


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
    _same_signals(fast.join_signals(fast._prefix_signals(hit, loop, fast._wind_free_prefix(hit.loop, loop, pre)),
                                     loop.signals(rest)), loop.signals(joined))
    with pytest.raises(ValueError, match="keys"):
        fast.join_signals({"t": pre.t}, {"t": rest.t, "j": rest.j})
    # three parts, each continuing the previous one
    more = hybrid.solve(loop.system, rest, rest.t_final + 10.0, 1000, check=False, **fast._solve_kw(loop))
    assert more.t.size > 5
    _same_signals(fast.join_signals(loop.signals(pre), loop.signals(rest), loop.signals(more)),
                  loop.signals(fast.join(joined, more)))
    with pytest.raises(ValueError, match="keys"):
        fast.join_signals({"t": pre.t}, {"t": rest.t}, {"t": more.t, "j": more.j})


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
    S = fast._prefix_signals(fresh, loop, fast._wind_free_prefix(fresh.loop, loop, fresh.sol))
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
    free = fast._wind_free_prefix(hit.loop, loop, pre)
    assert free
    copied, fired = fast._prefix_rule(hit, loop, _stop_rule(("settled", judged)), free)
    assert fired == fired_fed and copied.get_state() == fed.get_state()
    at_prefix = fed.get_state()
    assert (None if judged is None else tuple(sorted(judged))) in hit.rules
    # from there on both rules answer the same on every sample of the continuation
    seq_fed = [fed(rest.x[k], float(rest.t[k]), int(rest.j[k])) for k in range(1, rest.t.size)]
    seq_cp = [copied(rest.x[k], float(rest.t[k]), int(rest.j[k])) for k in range(1, rest.t.size)]
    assert seq_fed == seq_cp and fed.get_state() == copied.get_state()
    assert fed.get_state()["t_dep"] is not None and at_prefix["t_dep"] is None   # the state moved ...
    again, _ = fast._prefix_rule(hit, loop, judged, free)     # ... not the cached one (a copy was taken)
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
    free = fast._wind_free_prefix(fresh_other.loop, own, hit.sol)
    assert not free
    rule, fired = fast._prefix_rule(fresh_other, own, None, free)
    assert fresh_other.rules == {} and rule is not None
    ref = settled_stop(own, None)
    assert fired == fast._feed(ref, hit.sol) and rule.get_state() == ref.get_state()
    rule2, _ = fast._prefix_rule(fresh, own, None, fast._wind_free_prefix(fresh.loop, own, hit.sol))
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
    rule, fired = fast._prefix_rule(hit, loop, judged, fast._wind_free_prefix(hit.loop, loop, hit.sol))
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


def test_a_branched_run_decides_wind_free_once_and_both_levels_keep_their_reference(monkeypatch, clean_caches):
    judged = OPERATIONS["unberthing"].judged
    wind = {"wind.speed": 3.0, "wind.direction_from": 120.0, "sim.t_end": 300.0}
    runs = [point_overrides(BASE, m, wind) for m in "UNB1:0.5,UNB2:SW1".split(",")]
    free_calls, value_calls = [], []
    wind_free, values_at = fast._wind_free_prefix, fast._values_at
    monkeypatch.setattr(fast, "_wind_free_prefix", lambda *a: free_calls.append(a) or wind_free(*a))
    monkeypatch.setattr(fast, "_values_at", lambda *a: value_calls.append(a) or values_at(*a))
    before = dict(fast.STATS)
    for ov in runs:
        assert fast._branched(BASE, ov, ("settled", tuple(judged))) is not None
    assert len(free_calls) == len(runs)                               # once per branched run
    assert fast.STATS["from_departure"] - before["from_departure"] == len(runs)
    # a first-level entry per method (the unberthing keys are not wind keys), one departure entry
    # for the wind point, all _Prefix objects, each with its reference made once, on first use (the
    # departure entry's by the second method: its maker continues it with its own loop, unchecked)
    (first_a, first_b), (dep,) = fast._CACHE.values(), fast._DEP_CACHE.values()
    assert all(isinstance(e, fast._Prefix) for e in (first_a, first_b, dep))
    assert all(a[1] is e.sol for a, e in zip(value_calls, (first_a, first_b, dep)))
    assert dep.reference is dep.reference and len(value_calls) == 3
    assert fast._same_before(dep.loop, dep.loop, dep.sol, dep.reference)


def test_ctrl_input_rows_follow_the_resolved_wiring():
    from hybrid.composite import connect
    loop = closed_loop.build(scenario.load(BASE))
    m = loop.ctrl_subsystem.input_dim
    assert loop.system.input_sources(loop.ctrl_name) == (("plant", 0, m),)
    assert loop.system.input_sources("plant") == ((loop.ctrl_name, 0, 3),)
    assert loop._ctrl_input_rows() == list(range(m))
    obs = closed_loop.build(scenario.load(BASE, {"control.observer": True}))
    assert any(src == "observer" for src, _, _ in obs.system.input_sources(obs.ctrl_name))
    assert obs._ctrl_input_rows() is None
    # the same blocks with two controller inputs crossed: not the plant output's leading rows
    names = loop.ctrl_subsystem.input_names
    conn = {"plant.u": f"{loop.ctrl_name}.y"}
    conn.update({f"{loop.ctrl_name}.{s}": f"plant.{s}" for s in names})
    conn[f"{loop.ctrl_name}.{names[0]}"], conn[f"{loop.ctrl_name}.{names[1]}"] = f"plant.{names[1]}", f"plant.{names[0]}"
    crossed = connect([loop.plant_subsystem, loop.ctrl_subsystem], conn, signals="list")
    assert crossed.input_sources(loop.ctrl_name)[:2] == (("plant", 1, 2), ("plant", 0, 1))
    other = closed_loop.ClosedLoop(loop.config, loop.physical, crossed, loop.x0, loop.plant, loop.controller,
                                   loop.walls, loop.vessel, spec=loop.controller_spec, ctrl_name=loop.ctrl_name,
                                   ctrl_sub=loop.ctrl_subsystem, plant_subsystem=loop.plant_subsystem)
    assert other._ctrl_input_rows() is None
    # wired by index range instead of by name: the same resolved wiring, the same rows
    ranged = connect([loop.plant_subsystem, loop.ctrl_subsystem],
                     {"plant.u": f"{loop.ctrl_name}.y", f"{loop.ctrl_name}.u": f"plant.y[0:{m}]"}, signals="list")
    assert ranged.input_sources(loop.ctrl_name) == (("plant", 0, m),)
    with pytest.raises(Exception, match="no subsystem"):
        loop.system.input_sources("nothing")


def test_departure_signals_share_the_plant_entries(clean_caches):
    judged = OPERATIONS["unberthing"].judged
    wind = {"wind.speed": 3.0, "wind.direction_from": 120.0, "sim.t_end": 300.0}
    runs = [point_overrides(BASE, m, wind) for m in "UNB1:0.5,UNB2:SW1:ff".split(",")]
    res = [fast._branched(BASE, ov, ("settled", tuple(judged))) for ov in runs]
    (dep,) = fast._DEP_CACHE.values()
    assert dep.signals is not None and dep.loop is res[0].loop
    for r in res:                                    # the same signals as computed afresh
        _same_signals(r.signals, r.loop.signals(r.solution))
        m = metrics.compute(r.loop, r.solution, r.loop.signals(r.solution))
        assert repr(m) == repr(r.metrics)
    # the second method takes the departure prefix's plant entries (the same arrays), and computes
    # its own controller's
    a, b = res[0].loop, res[1].loop
    assert fast._same_plant(a, b)
    S = fast._departure_signals(dep, b)
    for k in closed_loop.ClosedLoop.PLANT_SIGNALS:
        assert S[k] is dep.signals[k]
    _same_signals(S, b.signals(dep.sol))
    assert fast._departure_signals(dep, a) is dep.signals
    # only the plant's entries are taken: a controller that holds otherwise at the quay gives its
    # own commands
    b.controller.hold = False
    S = fast._departure_signals(dep, b)
    assert not np.array_equal(S["tau_c"], dep.signals["tau_c"])
    _same_signals(S, b.signals(dep.sol))
    # not the same plant: another quay model, another controller; the signals are the loop's own
    rigid = closed_loop.build(scenario.load(BASE, {**runs[1], "quay.model": "rigid"}))
    own = closed_loop.build(scenario.load(BASE, {**runs[1],
                                                 "control.controller": "tests.docking.own_controller:TRANSIT"}))
    assert not fast._same_plant(a, rigid) and not fast._same_plant(a, own)
    with pytest.raises(ValueError, match="plant_from"):          # signals of other samples: refused
        b.signals(res[1].solution, plant_from=dep.signals)
    S = fast._departure_signals(dep, rigid)
    assert all(S[k] is not dep.signals[k] for k in closed_loop.ClosedLoop.PLANT_SIGNALS)
    _same_signals(S, rigid.signals(dep.sol))


def test_same_but():
    a = {"name": "x", "wind": {"speed": 1.0, "onset": 180.0}, "unberthing": {"method": "UNB1"}}
    b = {"name": "x", "wind": {"speed": 2.0, "onset": 180.0}, "unberthing": {"method": "UNB2"}}
    wind = lambda k: k in fast.WIND_KEYS                      # noqa: E731
    dep = lambda k: k.startswith(fast.DEPARTURE_KEYS)         # noqa: E731
    assert fast._same_but(a, a, wind) and not fast._same_but(a, b, wind) and not fast._same_but(a, b, dep)
    assert fast._same_but(a, {**b, "unberthing": a["unberthing"]}, wind)
    assert fast._same_but(a, {**b, "wind": a["wind"]}, dep)
    assert not fast._same_but(a, {**a, "wind": {"speed": 1.0, "onset": 100.0}}, wind)
    assert not fast._same_but(a, {**a, "wind": {"speed": 1.0}}, wind)          # a key missing
    assert not fast._same_but(a, {**a, "name": "y"}, wind) and not fast._same_but(a, {**a, "extra": 1}, wind)
    assert fast._same_but({**a, "speed": 1}, a, lambda k: k == "speed")       # a top-level key


def test_the_plant_reads_no_departure_key():
    """_same_plant rests on make_plant not reading the unberthing.* keys (DEPARTURE_KEYS): plants
    built from scenarios that differ in every one of them give the same maps, bit for bit, at
    every sample of a run with wind, contact and a departure."""
    from docking.envelope.methods import parse_methods
    other = {"unberthing.reset_distance": 0.3, "unberthing.switch_distance": 0.9,
             "unberthing.feedforward_accuracy": 0.8, "unberthing.feedforward_bias": [0.1, -0.1, 0.05],
             "unberthing.keep_compensation": False, "unberthing.reset_from": "quay"}
    wind = {"wind.speed": 3.0, "wind.direction_from": 120.0, "sim.t_end": 300.0}
    methods = parse_methods("UNB1:0.5,UNB1:adaptive,UNB2:SW1:ff")
    loops = [closed_loop.build(scenario.load(BASE, {**m.overrides, **wind, **extra}))
             for m in methods for extra in ({}, other)]
    assert len({repr(sorted(lp.config["unberthing"].items())) for lp in loops}) == len(loops)
    sol = loops[0].solve()
    X = np.asarray(sol.x)[:, loops[0].plant_slice]
    assert sol.jump_count > 0 and X.shape[0] > 50
    u = np.array([1.0, -2.0, 0.5])
    ref = loops[0]
    for lp in loops[1:]:
        assert fast._same_plant(ref, lp)
        assert np.array_equal(lp.x0[lp.plant_slice], ref.x0[ref.plant_slice])
        for xp in X:
            xl = xp.tolist()
            for fn in ("wind_body", "contact_force", "output"):
                assert getattr(lp.plant, fn)(xl) == getattr(ref.plant, fn)(xl), fn
            assert np.array_equal(lp.plant.flow(xp, u), ref.plant.flow(xp, u))
            assert [(o.penetration, o.in_contact) for o in lp.plant.contact(xl)] == \
                [(o.penetration, o.in_contact) for o in ref.plant.contact(xl)]
