"""The envelope's run function with its speed levers: settled stop and shared prefixes.

:func:`run_json` is :func:`docking.api.run_json` with

* ``settle``: the run stops once its verdict for the operation's judged criteria is settled
  (:mod:`docking.settle`);
* ``share_prefix``: runs that differ only in the wind (``wind.speed``, ``wind.direction_from``,
  ``wind.seed``, ``wind.spectrum``) share everything before ``wind.onset``: the wind is zero
  there (:class:`docking.wind.Wind` returns speed 0 for ``t < onset`` whatever its speed,
  direction or gusts). The first run of such a family in a worker process simulates the prefix
  once and keeps it (:data:`PREFIX_CACHE_SIZE` families per process); every run then continues
  from the prefix's last ``(x, t, j)`` with its own closed loop (``hybrid.solve(system, prefix,
  t_end)``) and the two arcs are joined into one solution.

Where a prefix ends: at the first accepted solver step end (or jump) at or after
``onset - BRANCH_BEFORE - sim.max_step`` (a ``stop`` rule, :func:`_at_or_after`). That is a
step end of the full run too, and every trial step up to it stays before ``onset -
BRANCH_BEFORE`` (no step is longer than ``sim.max_step``), so nothing in the prefix saw the
wind. The continuation carries the step size the solver would take next, so a branched run
takes the full run's steps: its solution is the full run's, bit for bit
(``tests/docking/test_envelope_levers.py`` checks the arrays, verdicts and switch times). A
prefix solved *to* a fixed time would clip its last step there and move every later step by
the solver's tolerance, which flips the verdict of a run on a knife edge (two events 7 us
apart decide between an abort and a hand-over at one point of the README's envelope).

A second level, the *departure prefix*: runs of one wind point that differ only in
``unberthing.*`` keys (the methods of an envelope, which act from departure on) share the quay
phase under that wind, up to the same kind of step end ``BRANCH_BEFORE + sim.max_step`` before
the departure, where most of a run's contact events are. The first such run in a worker
simulates it once (:data:`DEPARTURE_CACHE_SIZE` wind points per process) and each continues from
its end; the signals there that come from the plant alone are made once too, the controller's
per run (:func:`_departure_signals`). The envelope sends the runs of one departure family to one
worker as one job (:func:`departure_group`, ``run_tasks(group=)``), so that it is simulated once
per wind point, not once per worker that meets the wind point. The departure is predicted from the thesis supervisor's state at the end of the prefix
(``quay_time`` after the berthing switch, or ``departure_time``); only the thesis controller on
docking's plant takes this level, and the same checks as for the first level decide it (the
run's closed loop must give the same flow map and guards at the departure prefix's points,
which are all under the wind; its end must still be in the berthed mode with the same predicted
departure, and away from the jump set; a settle rule that decides inside it sends the run back
to the first level). The envelope orders each round's runs by wind, so a worker meets the
methods of one wind point one after another.

The branch is checked, never assumed: the run's closed loop must have the prefix's state
names and initial state, and its flow map, flow and jump guards must give the same values
as the prefix's closed loop at (a sample of) the prefix's points; otherwise the run is a full
run; so is a run whose prefix ends in or within :data:`BOUNDARY_MARGIN` of the jump set (a
controller timer expiring at the branch). A branched run that ends in a numerical failure
(a Zeno accumulation at the quay, say) is the full run's failure and is kept.
"""

from __future__ import annotations

import json
import time
from collections import OrderedDict

import numpy as np

#: Prefix families a worker process keeps (each one solution of ``[0, onset]``).
PREFIX_CACHE_SIZE = 16
#: Wind keys that act only from ``wind.onset`` on.
WIND_KEYS = ("wind.speed", "wind.direction_from", "wind.seed", "wind.spectrum")
#: Prefix points (evenly spread) at which the two closed loops' maps are compared.
CHECK_POINTS = 24

#: s: a prefix ends at least this long before ``wind.onset`` (or the departure), so that the
#: continued run meets it (a step of the flow map in t, or a jump) inside its own flow, as the
#: full run does.
BRANCH_BEFORE = 0.5
#: A prefix whose last state has a jump-set guard at most this (guard units) is not branched from.
BOUNDARY_MARGIN = 1e-6

#: Departure prefixes (one per wind point and family) a worker process keeps.
DEPARTURE_CACHE_SIZE = 32
#: Take the second level (the departure prefix); False leaves only the first (for benchmarks).
DEPARTURE_PREFIX = True
#: Scenario keys (by prefix) that act only from departure on: runs differing only in these share
#: the departure prefix.
DEPARTURE_KEYS = ("unberthing.",)
#: The envelope sends the runs of one departure family to one worker as one job
#: (:func:`departure_group`); False: one run per job, as before (for benchmarks).
GROUP_DEPARTURES = True

_CACHE = OrderedDict()
_DEP_CACHE = OrderedDict()
#: Counters of this process (for benchmarks and tests): runs branched, full, prefixes simulated,
#: departure prefixes simulated, runs continued from one.
STATS = {"branched": 0, "full": 0, "prefixes": 0, "departures": 0, "from_departure": 0}


def run_json(scenario_name, overrides=None, *, judged=None, settle=True, share_prefix=True):
    """:func:`docking.api.run_json` with the envelope's levers (module docstring).

    Parameters
    ----------
    scenario_name : str
    overrides : dict, optional
    judged : sequence of str, optional
        The operation's judged criteria for the settled stop (None: every criterion).
    settle, share_prefix : bool
    """
    return run(scenario_name, overrides, judged=judged, settle=settle, share_prefix=share_prefix).to_json()


def run(scenario_name, overrides=None, *, judged=None, settle=True, share_prefix=True):
    """Like :func:`docking.run`, with the levers; returns a :class:`docking.RunResult`."""
    from .. import api, scenario
    stop_when = (("settled", tuple(judged)) if judged is not None else "settled") if settle else None
    if share_prefix:
        res = _branched(scenario_name, scenario.check_overrides(overrides), stop_when)
        if res is not None:
            # a numerical failure too is the full run's: the branched run takes its steps (until
            # issue 12's second session a prefix clipped its last step, and a failing branched run
            # was redone in full so that the restart could not decide a verdict)
            STATS["branched"] += 1
            return res
    STATS["full"] += 1
    return api.run(scenario_name, overrides, stop_when=stop_when)


def _solve_kw(loop):
    sim = loop.physical["sim"]
    return dict(rtol=sim["rtol"], atol=sim["atol"], max_step=sim["max_step"], method=sim["method"])


def _key(scenario_name, overrides, drop):
    """A family's key: the scenario and its overrides but those for which ``drop(key)`` is true."""
    rest = {k: v for k, v in overrides.items() if not drop(k)}
    return json.dumps([str(scenario_name), sorted((k, repr(v)) for k, v in rest.items())])


def _family(scenario_name, overrides):
    """Runs that share the first level: every override but the wind keys."""
    return _key(scenario_name, overrides, lambda k: k in WIND_KEYS)


def _cached(cache, key, size, counter, make):
    """``cache[key]``, made by ``make()`` (and counted in ``STATS[counter]``) if missing; the
    cache keeps the ``size`` most recently used entries."""
    hit = cache.get(key)
    if hit is not None:
        cache.move_to_end(key)
        return hit
    hit = cache[key] = make()
    STATS[counter] += 1
    while len(cache) > size:
        cache.popitem(last=False)
    return hit


def _near_jump_set(loop, sol):
    """The end of ``sol`` is in or within :data:`BOUNDARY_MARGIN` of ``loop``'s jump set."""
    return float(loop.system.jump_set.guard()(sol.x_final, sol.t_final, sol.j_final)) <= BOUNDARY_MARGIN


class _Prefix(tuple):
    """A cached prefix, of either level: the pair ``(loop, sol)`` (its closed loop and its solution,
    from ``t = 0`` or continuing the first level), with what every run continuing it would
    otherwise recompute on it, made once, on first use:

    * ``reference``: the prefix loop's flow map and guards at the :data:`CHECK_POINTS` points
      :func:`_same_before` compares (the prefix loop is fixed, so its side of the comparison is);
    * ``signals``: ``loop.signals(sol)`` (first level: :func:`_prefix_signals`; departure level:
      :func:`_departure_signals`, which reuses only its plant entries);
    * first level only: ``rules``, per judged criteria, whether the settled-stop rule fired on
      the prefix and its state after the prefix's last sample (:func:`_prefix_rule`).
    """

    def __new__(cls, loop, sol):
        self = super().__new__(cls, (loop, sol))
        self._reference = None
        self.signals = None
        self.rules = {}
        return self

    @property
    def loop(self):
        return self[0]

    @property
    def sol(self):
        return self[1]

    @property
    def reference(self):
        if self._reference is None:
            self._reference = _values_at(self.loop.system, self.sol, _check_indices(self.sol))
        return self._reference

    def own_signals(self):
        """``signals``: ``loop.signals(sol)`` with the prefix's own loop, made on the first call."""
        if self.signals is None:
            self.signals = self.loop.signals(self.sol)
        return self.signals


def _at_or_after(t_b):
    """A ``stop`` rule: true from time ``t_b`` on."""
    t_b = float(t_b)
    return lambda x, t, j: t >= t_b


def _branch_time(t_event, sim):
    """Where a prefix that must end ``BRANCH_BEFORE`` before ``t_event`` starts looking for its end:
    its last step (at most ``sim.max_step`` long, ``sim`` the scenario's table) then ends, and every
    trial step before it stays, before ``t_event - BRANCH_BEFORE``."""
    return float(t_event) - BRANCH_BEFORE - float(sim["max_step"])


def _ended_between(sol, t_lo, t_hi):
    """``sol`` was stopped by :func:`_at_or_after` (``t_lo``) no later than ``t_hi``."""
    return str(sol.termination) == "STOPPED" and t_lo <= sol.t_final <= t_hi


def _prefix(scenario_name, overrides, cfg, t_b):
    import hybrid

    from .. import closed_loop
    def make():
        loop = closed_loop.build(cfg)
        # the first accepted step end (or jump) at or after t_b: a natural end of the full run's
        # step, so that the continuation (which carries the solver's next step size) repeats the
        # full run bit for bit (a prefix solved *to* t_b would clip its last step there)
        sol = hybrid.solve(loop.system, loop.x0, (0.0, float(cfg["sim"]["t_end"])), 100_000,
                           stop=_at_or_after(t_b), **_solve_kw(loop))
        return _Prefix(loop, sol)
    return _cached(_CACHE, (_family(scenario_name, overrides), float(t_b)), PREFIX_CACHE_SIZE, "prefixes", make)


def _check_indices(sol):
    n = len(sol.t)
    return sorted(set(np.linspace(0, n - 1, min(n, CHECK_POINTS)).astype(int).tolist()))


def _values_at(system, sol, ks):
    """``[(f, h_C, h_D)]`` of a system at the samples ``ks`` of a solution."""
    hc, hd = system.flow_set.guard(), system.jump_set.guard()
    out = []
    for k in ks:
        x, t, j = sol.x[k], float(sol.t[k]), int(sol.j[k])
        out.append((np.asarray(system._f(x, t, j), dtype=float), float(hc(x, t, j)), float(hd(x, t, j))))
    return out


def _same_before(loop_p, loop, sol, reference=None):
    """The two closed loops agree on the prefix: state names, x0, and f and both guards at its points.

    ``reference``: ``_values_at(loop_p.system, sol, _check_indices(sol))`` when already computed
    (the prefix loop's side of the comparison; a :class:`_Prefix` keeps it, ``reference``).
    """
    if tuple(loop_p.state_names) != tuple(loop.state_names):
        return False
    if not np.array_equal(np.asarray(loop_p.x0, dtype=float), np.asarray(loop.x0, dtype=float)):
        return False
    ks = _check_indices(sol)
    if reference is None:
        reference = _values_at(loop_p.system, sol, ks)
    B = loop.system
    hcB, hdB = B.flow_set.guard(), B.jump_set.guard()
    for k, (fA, hcA, hdA) in zip(ks, reference):
        x, t, j = sol.x[k], float(sol.t[k]), int(sol.j[k])
        if not np.array_equal(fA, np.asarray(B._f(x, t, j), dtype=float)):
            return False
        if hcA != float(hcB(x, t, j)) or hdA != float(hdB(x, t, j)):
            return False
    return True


def _thesis_on_own_plant(loop):
    """``loop`` is the thesis controller (the registered factory :func:`docking.closed_loop.thesis_controller`,
    a :class:`docking.supervisor.DockingController`) on docking's own plant (:class:`docking.plant.Plant`,
    no controller's ``make_plant``): what the provable shortcuts of this module know the workings of."""
    from ..closed_loop import thesis_controller
    from ..plant import Plant
    from ..supervisor import DockingController
    spec = loop.controller_spec
    return (spec is not None and spec.factory is thesis_controller and spec.make_plant is None
            and type(loop.plant) is Plant and isinstance(loop.controller, DockingController))


def _wind_free_prefix(loop_p, loop, sol):
    """True when the prefix's per-sample products (signals, the settle rule's state) made with
    ``loop_p`` are those ``loop`` would make: provably, not by sampling.

    The two resolved scenarios must differ in nothing but :data:`WIND_KEYS` (checked here; a
    family of :func:`_family` is such a set). With
    docking's own plant (:class:`docking.plant.Plant`, its :class:`docking.wind.Wind`) and the
    thesis controller (which reads the wind only through the plant's ``Xw, Yw, Nw`` outputs), the
    wind keys act only through ``Wind.speed_direction(t)``, which is 0 for ``t < onset`` whatever
    they are; :meth:`Plant.wind_body` then returns exactly ``(0, 0, 0)``. So every per-sample
    signal and the rule's contact tests are the same functions of the state at every prefix
    sample whose plant time is before the onset (the onset itself is not a wind key; it is
    compared too). The observer's noise seed is ``wind.seed``, but no signal reads the noise
    (the observer's estimates are states). Any other plant or controller: False (recompute).
    """
    from ..wind import Wind
    for lp in (loop_p, loop):
        if not _thesis_on_own_plant(lp) or type(lp.plant.wind) is not Wind:
            return False
    if not _same_but(loop_p.config, loop.config, lambda k: k in WIND_KEYS):
        return False
    onset = float(loop.plant.wind.onset)
    if float(loop_p.plant.wind.onset) != onset:
        return False
    if tuple(loop_p.state_names) != tuple(loop.state_names):
        return False
    T = np.asarray(sol.x)[:, loop.index("plant.t")]
    return bool(T.size) and bool(np.all(T < onset))


_MISSING = object()


def _same_but(cfg_a, cfg_b, drop):
    """The two resolved scenarios are equal but for keys ``section.key`` (or top-level ``key``)
    for which ``drop`` is true (only the sections that differ are looked into)."""
    for sec in cfg_a.keys() | cfg_b.keys():
        a, b = cfg_a.get(sec, _MISSING), cfg_b.get(sec, _MISSING)
        if a == b:
            continue
        if isinstance(a, dict) and isinstance(b, dict):
            if any(not drop(f"{sec}.{k}") and a.get(k, _MISSING) != b.get(k, _MISSING)
                   for k in a.keys() | b.keys()):
                return False
        elif not drop(sec):
            return False
    return True


def _prefix_signals(hit, loop, free):
    """``loop.signals(hit.sol)``, made once per prefix when ``free``, :func:`_wind_free_prefix`'s
    answer for ``(hit.loop, loop, hit.sol)``, allows."""
    return hit.own_signals() if free else loop.signals(hit.sol)


def join_signals(*parts):
    """The signals of ``join(a, b)`` from those of ``a`` and of ``b`` (``b``'s first sample is ``a``'s last);
    of ``join(join(a, b), c)`` from those of ``a``, ``b`` and ``c``, and so on.

    Every entry of :meth:`docking.closed_loop.ClosedLoop.signals` is a per-sample function of
    the state, so ``signals(join(a, b))`` is row-wise ``signals(a)`` followed by ``signals(b)[1:]``.
    """
    first = parts[0]
    for S in parts[1:]:
        if set(S) != set(first):
            raise ValueError(f"the signal sets have different keys: {sorted(set(first) ^ set(S))}")
    return {k: np.concatenate([np.asarray(first[k])] + [np.asarray(S[k])[1:] for S in parts[1:]]) for k in first}


def _prefix_rule(hit, loop, stop_rule, free):
    """The settled-stop rule for ``loop``, fed the prefix's samples: ``(rule, fired)`` or ``(None, False)``.

    The rule keeps state (:func:`docking.settle.settled_stop`). Where ``free``
    (:func:`_wind_free_prefix`'s answer for ``(hit.loop, loop, hit.sol)``) holds, its state after
    the prefix is the same for every run of the family, so the prefix is fed once and each run's
    rule starts from a copy of that state; otherwise it is fed here.
    """
    from ..settle import settled_stop
    rule = settled_stop(loop, stop_rule, keep_contacts=True)      # signals reuse its contact outputs
    if rule is None:
        return None, False
    pre = hit.sol
    key = None if stop_rule is None else tuple(sorted(stop_rule))
    if not free:
        return rule, _feed(rule, pre)
    got = hit.rules.get(key)
    if got is None:
        ref = settled_stop(hit.loop, stop_rule)
        got = (_feed(ref, pre), ref.get_state())
        hit.rules[key] = got
    fired, state = got
    rule.set_state(state)
    return rule, fired


def _feed(rule, sol):
    """Feed ``rule`` every sample of ``sol`` in order; True if it fired at one (then stop feeding)."""
    X, T, J = sol.x, sol.t, sol.j
    for k in range(len(T)):
        if rule(X[k], float(T[k]), int(J[k])):
            return True
    return False


def _departure_family(scenario_name, overrides):
    """Runs that share a departure prefix: every override but the departure keys (wind included)."""
    return _key(scenario_name, overrides, lambda k: k.startswith(DEPARTURE_KEYS))


def departure_group(scenario_name, overrides):
    """The group of a run for :func:`docking.campaign.run_tasks` (``group=``): runs that may share a
    departure prefix (:func:`_departure_family`) are sent to one worker together. A string."""
    return _departure_family(scenario_name, dict(overrides))


def _departure_time(loop, pre):
    """The thesis supervisor's departure time (s) as its state at the end of ``pre`` fixes it: it is
    in the berthed mode there and departs ``quay_time`` after entering it (or at ``departure_time``).
    None for any other controller or mode."""
    ctrl = loop.controller
    if not _thesis_on_own_plant(loop) or "berthed" not in loop.phases:
        return None
    x = pre.x_final
    if int(loop.mode_of(x)[0]) != loop.phases["berthed"]:
        return None
    if ctrl.departure_time is not None:
        return float(ctrl.departure_time)
    return float(pre.t_final) + ctrl.quay_time - float(x[loop.index(f"{loop.ctrl_name}.t_mode")])


def _departure_prefix(scenario_name, overrides, hit, loop, t_end):
    """The run's departure prefix, or None: a :class:`_Prefix` whose solution continues ``hit.sol``
    to ``departure - BRANCH_BEFORE``."""
    import hybrid
    pre = hit.sol
    t_dep = _departure_time(loop, pre)
    if t_dep is None:
        return None
    t_b = _branch_time(t_dep, loop.physical["sim"])
    if not (pre.t_final < t_b and t_dep < t_end):
        return None

    def make():
        mid = hybrid.solve(loop.system, pre, t_end, 100_000 - int(pre.j_final), check=False, stop=_at_or_after(t_b),
                           **_solve_kw(loop))
        return _Prefix(loop, mid)
    dep = _cached(_DEP_CACHE, (_departure_family(scenario_name, overrides), float(t_b)),
                  DEPARTURE_CACHE_SIZE, "departures", make)
    loop_m, mid = dep
    if not _ended_between(mid, t_b, t_dep - BRANCH_BEFORE):
        return None
    # still berthed at its end (no abort or early departure under this wind), and not at a boundary
    t_dep_end = _departure_time(loop, mid)
    if t_dep_end is None or abs(t_dep_end - t_dep) > 1e-6:
        return None
    if _near_jump_set(loop, mid):
        return None
    if loop_m is not loop and not _same_before(loop_m, loop, mid, dep.reference):
        return None
    return dep


def _same_plant(loop_a, loop_b):
    """True when the two closed loops' plants give the same per-sample signals
    (:data:`docking.closed_loop.ClosedLoop.PLANT_SIGNALS`) at every state: provably, not by sampling.

    Both must be the thesis controller on docking's own plant (:func:`_thesis_on_own_plant`: the
    plant made by :func:`docking.plant.make_plant` from the resolved scenario, which the thesis
    factory leaves as it is) and the two resolved scenarios must differ in nothing but
    :data:`DEPARTURE_KEYS` (checked here; a departure family is such a set), which configure the
    controller's departure and which ``make_plant`` does not read (a test builds plants that differ
    in every one of them). The controller's entries (``tau_c``, ``tau_pid``) may differ: the
    thesis's hold at the quay reads the feed-forward's ``unberthing.*`` settings.
    """
    if not (_thesis_on_own_plant(loop_a) and _thesis_on_own_plant(loop_b)):
        return False
    return _same_but(loop_a.config, loop_b.config, lambda k: k.startswith(DEPARTURE_KEYS))


def _departure_signals(dep, loop):
    """``loop.signals(dep.sol)``, the departure prefix's plant entries made once per prefix (with
    its own loop, kept in ``dep.signals``) where :func:`_same_plant` allows; the controller's are
    ``loop``'s own."""
    if not _same_plant(dep.loop, loop):
        return loop.signals(dep.sol)
    S = dep.own_signals()
    return S if loop is dep.loop else loop.signals(dep.sol, plant_from=S)


def _branched(scenario_name, overrides, stop_when):
    """The run continued from its family's prefix, or None (then a full run is made)."""
    import hybrid

    from .. import closed_loop, metrics, scenario
    from ..api import RunResult, _stop_rule
    from ..settle import judged_solution
    cfg = scenario.load(scenario_name, overrides)
    w, sim = cfg["wind"], cfg["sim"]
    onset = float(w["onset"])
    if not (0.0 < onset < float(sim["t_end"])):
        return None
    t0 = time.perf_counter()
    t_b = _branch_time(onset, sim)
    if t_b <= 0.0:
        return None
    hit = _prefix(scenario_name, overrides, cfg, t_b)
    loop_p, pre = hit
    if not _ended_between(pre, t_b, onset - BRANCH_BEFORE):
        return None
    loop = closed_loop.build(cfg)
    if not _same_before(loop_p, loop, pre, hit.reference):
        return None
    # the observer's measurement noise is seeded by wind.seed and drawn at the sensor's jumps:
    # another seed, another prefix (_same_before sees it only through f at its sampled points)
    if loop.obs and cfg["wind"]["seed"] != loop_p.config["wind"]["seed"]:
        return None
    # a prefix ending in or near the jump set (a timer of the controller expiring at the onset)
    # would make the continuation decide at a boundary the full run crosses inside a step: full run
    if _near_jump_set(loop, pre):
        return None
    free = _wind_free_prefix(loop_p, loop, pre)
    kw = _solve_kw(loop)
    rule = None
    if stop_when is not None:
        rule, fired = _prefix_rule(hit, loop, _stop_rule(stop_when), free)
        if fired:
            return None
        if rule is not None:
            kw["stop"] = rule
    t_end = float(sim["t_end"])
    start = pre
    dep = _departure_prefix(scenario_name, overrides, hit, loop, t_end) if DEPARTURE_PREFIX else None
    if dep is not None:
        state = rule.get_state() if rule is not None else None
        if rule is not None and _feed(rule, dep.sol):
            rule.set_state(state)        # decided under the wind at the quay: continue from the prefix
            dep = None
        else:
            start = dep.sol
            STATS["from_departure"] += 1
    after = hybrid.solve(loop.system, start, t_end, 100_000 - int(start.j_final), check=False, **kw)
    parts = [_prefix_signals(hit, loop, free)]
    rest = after
    if dep is not None:
        parts.append(_departure_signals(dep, loop))
        rest = join(dep.sol, after)
    sol = join(pre, rest)
    parts.append(loop.signals(after, contacts=getattr(rule, "contacts", None)))
    S = join_signals(*parts)
    m = metrics.compute(loop, sol, S)
    ok, crit, why = metrics.evaluate(loop, judged_solution(sol), m, S)
    return RunResult(cfg["name"], cfg, loop, sol, m, ok, crit, why, time.perf_counter() - t0, S)


def join(a, b):
    """One :class:`hybrid.HybridSolution` of ``a`` followed by ``b``, which continues it.

    ``b`` starts at ``a``'s last ``(x, t, j)`` (``hybrid.solve(system, a, t_end)``); the flow
    that spans the seam becomes one segment (its dense outputs joined).
    """
    from scipy.integrate import OdeSolution

    from hybrid.solution import FlowSegment, HybridSolution
    if b.t[0] != a.t_final or b.j[0] != a.j_final:
        raise ValueError(f"b must start at a's last (t, j) = ({a.t_final!r}, {a.j_final}), "
                         f"got ({b.t[0]!r}, {b.j[0]})")
    t = np.concatenate([a.t, b.t[1:]])
    j = np.concatenate([a.j, b.j[1:]])
    x = np.concatenate([a.x, b.x[1:]])
    sa, sb = a.segments[-1], b.segments[0]
    ts = np.concatenate([sa.t, sb.t[1:]])
    xs = np.concatenate([sa.x, sb.x[1:]])
    dense = None
    if sa.dense is not None and sb.dense is not None:
        dense = OdeSolution(ts, list(sa.dense.interpolants) + list(sb.dense.interpolants))
    elif sa.t.size == 1 and sb.dense is not None:
        dense = sb.dense
    elif sb.t.size == 1 and sa.dense is not None:
        dense = sa.dense
    ts.setflags(write=False)
    xs.setflags(write=False)
    seam = FlowSegment(sa.j, ts, xs, dense)
    segments = list(a.segments[:-1]) + [seam] + list(b.segments[1:])
    return HybridSolution(t, j, x, b.termination, b.message, segments, b.state_names, a.nfev + b.nfev,
                          a.nsteps + b.nsteps, jump_labels=list(a.jump_labels) + list(b.jump_labels),
                          state_units=b.state_units, time_unit=b.time_unit, zeno_time=b.zeno_time)
