"""Metrics of a docking run and its success criteria.

Every metric is in SI units and ``None`` where the run never got there
(docs/design.md §6):

========================  ===================================================================
berthing_time             s, the berthing switch (sup 1 -> 2)
first_contact_time        s, first contact with any wall
impact_speed              m/s, largest normal speed of an impact before departure
first_impact_speed        m/s, normal speed of the first impact (the berthing arrival)
max_bounce                m, largest distance from a wall after first touching it, before departure
unberthing_start          s, departure (sup 2 -> 3)
clear_time                s, first time after departure at which the vessel is at least
                          ``switch_distance`` from every wall
clear_duration            s, ``clear_time - unberthing_start``
handover_time             s, UNB2 hand-over to DP (sup 3 -> 4)
recontact                 bool, after departure, a contact with a wall the vessel had been at
                          least ``criteria.recontact_clearance`` away from (a slam)
recontact_speed           m/s, largest normal speed of such a re-contact
max_thrust_utilisation    max over time and DOF of |tau produced| / tau_max
final_pose_error          m, distance to the final set-point at the end
final_heading_error       rad, heading error at the end
max_penetration           m, deepest penetration of any wall, on the dense output
slide_distance            m, after departure, the largest path length along one wall while
                          within ``criteria.recontact_clearance`` of it (in contact or bouncing
                          along it); 0 before departure
berthing_slide_distance   m, the same from the start to departure (the slide into the berth)
impact_speed_full_scale   m/s, impact_speed Froude-scaled to full size (beside
                          pianc_berthing_speed, 0.15 m/s: PIANC 2002 WG33)
berthing_energy_full_scale J, 1/2 (m + m_A,22) v^2 at full scale (m + m_A,22 = vessel.M[1][1])
fender_rated_energy_full_scale  J, the default fender's rated energy (quay.model = fender)
hold_lost, hold_lost_time bool, s: the supervisor reported it cannot hold at the quay
aborted, abort_time,      bool, s, str: the unberthing was aborted to the safe mode (cause:
abort_cause               re-contact, slide, not clear)
========================  ===================================================================

Impacts (``impact_speed``, ``recontact_speed``) are read from the jump records: at every jump
where a wall's contact turns on or the normal velocity into it drops (a rigid impulse), the
normal speed before the jump.

Success criteria (scenario table ``[criteria]``; defaults in docking.scenario):

* the run ended normally (T_END);
* berthed (the berthing switch happened) and touched the quay;
* held at the quay: ``max_bounce <= criteria.max_bounce`` (default 0.15 m: the
  thesis's observation, section 6.1, that the vessel bounces back less than 15 cm);
* departed, and cleared every wall by ``switch_distance`` within
  ``criteria.clear_within`` seconds (default 60 s at model scale);
* no re-contact after leaving (``criteria.no_recontact``, default on: no slam);
* optional: ``impact_speed <= criteria.max_impact_speed`` (off by default; PIANC WG33 gives
  0.10-0.15 m/s full scale for good, sheltered berthing, i.e. 0.018-0.027 m/s at 1:30), and
  ``final_pose_error <= criteria.max_final_error``.

A failed run carries the first criterion it failed, in words (``failure``) and as a key
(``failed_criterion``).

Any controller: the mode-based metrics come from the *phases* a controller declares
(:class:`docking.Controller`: ``berthed``, ``departed``, ``handover``; the thesis controller
declares them all, ``handover`` with UNB2 only). ``berthing_time`` is the first time the
controller is in the ``berthed`` phase's mode or a later one, ``unberthing_start`` likewise with
``departed``, ``handover_time`` with ``handover``. Where a phase is not declared those metrics
are None and the criteria that need them (``berthed``; ``departed``, ``clear_within`` and
``no_recontact``) are skipped; ``metrics["_skipped"]`` (``RunResult.skipped_criteria``) says which
and why.
"""

from __future__ import annotations

import math

import numpy as np

from .controllers import wall_distances
from .kinematics import body_to_ned_velocity, wrap_angle

__all__ = ["CRITERIA", "compute", "evaluate", "wall_label"]

#: The success criteria, in the order :func:`evaluate` checks them (it reports the first that
#: fails). ``aborted`` fails a run whose unberthing the supervisor aborted (issue 10); it is checked
#: after ``departed`` and before the criteria of the departure, which an aborted run does not reach.
#: ``quay_held`` fails a run more than its contact model's give-way depth past a wall
#: (:meth:`docking.contact.ContactModel.gives_way`: the step model's bounded force was exceeded).
CRITERIA = ("termination", "quay_held", "berthed", "max_impact_speed", "max_bounce", "departed", "aborted",
            "clear_within", "no_recontact", "max_final_error")


def wall_label(wall):
    """A wall in words for messages: ``wall through (N, E) at beta deg``."""
    return f"wall through ({wall.point[0]:g}, {wall.point[1]:g}) at {math.degrees(wall.beta):g} deg"


def _first(mask, t):
    idx = np.flatnonzero(mask)
    return float(t[idx[0]]) if idx.size else None


def _own_penetration(loop):
    """The loop's quay when its contact model reports a penetration of its own (``hull``: the hull's,
    not the reference point's, :meth:`docking.contact.ContactModel.contact_penetration`), else None."""
    from .contact import ContactModel
    quay = getattr(getattr(loop, "plant", None), "quay", None)
    model = getattr(quay, "contact", None)
    if model is None or type(model).contact_penetration is ContactModel.contact_penetration:
        return None
    return quay


def _dist_fn(loop):
    """Distances to every wall as a function of the composite state (for dense-output refinement).

    The same distances as the ``penetration`` signal (its negative): the reference point's, or, with
    a contact model that reports its own penetration (``hull``), the model's."""
    quay = _own_penetration(loop)
    if quay is not None:
        ps = loop.plant_slice
        contact = loop.plant.contact

        def own(x):
            return np.array([-o.penetration for o in contact(np.asarray(x)[ps].tolist())])
        return own
    iN, iE = loop.index("plant.N"), loop.index("plant.E")
    geo = [(math.cos(w.beta), math.sin(w.beta), w.point) for w in loop.walls]

    def dist(x):
        n, e = x[iN], x[iE]
        return np.array([-((n - p[0]) * c + (e - p[1]) * s) for c, s, p in geo])
    return dist


def _refine_crossing(sol, k, g):
    """Time in (t[k-1], t[k]] where g(x) turns >= 0, from the flow segment's dense output.

    Falls back to t[k] when the two samples lie in different flows or no interpolant exists.
    """
    t, j = sol.t, sol.j
    if k == 0 or j[k] != j[k - 1] or t[k] == t[k - 1]:
        return float(t[k])
    seg = sol.segment(int(j[k]))
    if seg.dense is None:
        return float(t[k])
    from scipy.optimize import brentq
    a, b = float(t[k - 1]), float(t[k])
    ga, gb = g(seg(a)), g(seg(b))
    if not (ga < 0.0 <= gb):
        return b
    return float(brentq(lambda s: g(seg(s)), a, b, xtol=1e-9))


def _refine_max(sol, k, f):
    """Largest f(x) near sample k, from the dense output of the flow(s) around it."""
    best = f(sol.x[k])
    t, j = sol.t, sol.j
    for lo, hi in ((k - 1, k), (k, k + 1)):
        if lo < 0 or hi >= t.size or j[lo] != j[hi] or t[hi] == t[lo]:
            continue
        seg = sol.segment(int(j[lo]))
        if seg.dense is None:
            continue
        for s in np.linspace(t[lo], t[hi], 17)[1:-1]:
            best = max(best, f(seg(s)))
    return float(best)


def compute(loop, sol, S=None):
    """Metrics dict of a solved closed loop (``S``: :meth:`ClosedLoop.signals`, computed if None)."""
    if S is None:
        S = loop.signals(sol)
    t, sup = S["t"], S["sup"]
    phys = loop.physical
    walls = loop.walls
    phases = _phases(loop)
    m = {}

    k_abort = phases.get("aborted")

    def phase_time(phase):
        k = phases.get(phase)
        if k is None:
            return None
        if phase == "handover" and k_abort is not None and k_abort != k:
            return _first(sup == k, t)          # an abort straight from UNB2 is not a hand-over
        return _first(sup >= k, t)

    m["berthing_time"] = phase_time("berthed")
    m["unberthing_start"] = phase_time("departed")
    m["handover_time"] = phase_time("handover")
    contact = S["in_contact"]
    any_contact = contact.any(axis=1)
    m["first_contact_time"] = _first(any_contact, t)
    dist = -S["penetration"]                    # distance to each wall, m
    dist_fn = _dist_fn(loop)
    m["max_penetration"] = _max_penetration(loop, sol, S, dist_fn)

    X = np.asarray(sol.x)
    impacts = _impacts(loop, sol, X)           # (t, wall, speed), every contact, every model
    t_dep = m["unberthing_start"]
    before = [s for (tk, i, s) in impacts if t_dep is None or tk <= t_dep]
    m["impact_speed"] = max(before) if before else None
    m["first_impact_speed"] = impacts[0][2] if impacts else None

    # bounce: after first touching each wall, the largest distance from it while at the quay
    bounce = 0.0
    touched = False
    for i in range(len(walls)):
        ti = _first(contact[:, i], t)
        if ti is None:
            continue
        touched = True
        sel = (t >= ti) & ((t <= t_dep) if t_dep is not None else True)
        if sel.any():
            k = int(np.flatnonzero(sel)[np.argmax(dist[sel, i])])
            bounce = max(bounce, _refine_max(sol, k, lambda x, i=i: dist_fn(x)[i]))
    m["max_bounce"] = bounce if touched else None

    # clearance after departure
    d_sw = phys["unberthing"]["switch_distance"]
    m["clear_time"] = m["clear_duration"] = None
    m["recontact"] = False
    m["recontact_speed"] = None
    if t_dep is not None:
        after = t >= t_dep
        clear = after & np.all(dist >= d_sw - 1e-9, axis=1)
        idx = np.flatnonzero(clear)
        if idx.size:
            m["clear_time"] = _refine_crossing(sol, int(idx[0]), lambda x: float(dist_fn(x).min()) - d_sw)
        if m["clear_time"] is not None:
            m["clear_duration"] = m["clear_time"] - t_dep
        # re-contact: touching a wall again after having been clear of it by recontact_clearance
        clearance = phys["criteria"]["recontact_clearance"]
        first_again = None
        for i in range(len(walls)):
            away = _first(after & (dist[:, i] >= clearance), t)
            if away is None:
                continue
            tk = _first((t > away) & contact[:, i], t)
            if tk is not None and (first_again is None or tk < first_again[0]):
                first_again = (tk, i, away)
        if first_again is not None:
            m["recontact"] = True
            m["recontact_time"] = first_again[0]
            speeds = [s for (tk, i, s) in impacts if tk >= first_again[2] and i == first_again[1]]
            m["recontact_speed"] = max(speeds) if speeds else 0.0
    tau_max = np.asarray(loop.plant.tau_max)
    m["max_thrust_utilisation"] = float(np.max(np.abs(S["tau"]) / tau_max))
    fin = phys["mission"]["final"]
    m["final_pose_error"] = float(math.hypot(S["N"][-1] - fin[0], S["E"][-1] - fin[1]))
    dpsi = wrap_angle(S["psi"][-1] - math.radians(fin[2]))
    m["final_heading_error"] = float(abs(dpsi))
    # the drag the slide abort watches: after departure; the berthing's own slide into the berth apart
    m["slide_distance"] = _slide_distance(loop, S, t0=t_dep) if t_dep is not None else 0.0
    m["berthing_slide_distance"] = _slide_distance(loop, S, t1=t_dep)
    m.update(_energy(loop, m["impact_speed"]))
    m.update(_events(loop, X, t, sup, phases))
    m["_impacts"] = impacts
    m["_skipped"] = _skipped(loop, phases)
    return m


#: Design berthing speed, full scale, good/sheltered conditions (PIANC 2002, WG33 "Guidelines for
#: the design of fender systems", Brolsma curves: 0.10-0.15 m/s); the upper end.
PIANC_BERTHING_SPEED_FULL = 0.15


def _normal_speeds(loop, X):
    """Normal speed into every wall (m/s, > 0 towards it) at composite states ``X`` (n, dim)."""
    ip, iu, iv = loop.index("plant.psi"), loop.index("plant.u_b"), loop.index("plant.v_b")
    vn, ve = body_to_ned_velocity(X[:, ip], X[:, iu], X[:, iv])
    return np.stack([vn * math.cos(w.beta) + ve * math.sin(w.beta) for w in loop.walls], axis=1)


def _impacts(loop, sol, X):
    """Every impact ``(t, wall, normal speed)`` read from the jump records.

    An impact is a jump at which a wall's contact mode turns on (the step and fender models'
    arrival) or at which the normal velocity into the wall drops (a rigid impulse); its speed
    is the normal velocity *before* the jump (sample ``k - 1``), the model's own memory aside.
    """
    names = loop.state_names
    n_w = len(loop.walls)
    mode_cols = [names.index(f"plant.wall{i}.mode") for i in range(n_w)]
    ks = np.asarray(sol.jump_indices, dtype=int)
    ks = ks[ks > 0]
    if not ks.size:
        return []
    vin_pre = _normal_speeds(loop, X[ks - 1])
    vin_post = _normal_speeds(loop, X[ks])
    dist = _dist_fn(loop)
    d_pre = np.array([dist(x) for x in X[ks - 1]])
    # at the wall: event location puts a jump within ulps of the contact; 1 um at model scale
    tol = 1e-6 * float(loop.config.get("scale", 1.0))
    t = np.asarray(sol.t)
    out = []
    for a, k in enumerate(ks):
        for i, cm in enumerate(mode_cols):
            v0, v1 = vin_pre[a, i], vin_post[a, i]
            arrival = X[k - 1, cm] < 0.5 <= X[k, cm]
            impulse = v0 > 0.0 and v0 - v1 > 1e-9 * max(1.0, abs(v0))
            if (arrival or impulse) and v0 > 0.0 and d_pre[a, i] <= tol:
                out.append((float(t[k]), i, float(v0)))
    return out


def _max_penetration(loop, sol, S, dist_fn):
    """Deepest penetration of any wall (m), from the dense output.

    A maximum of the penetration p(t) inside a flow is where its rate, the normal velocity into the
    wall, turns from positive to negative: every such sign change between two samples of one flow
    is located on the flow's dense output (brentq) and p read there; the samples themselves count
    too (a maximum at a jump or at the ends).
    """
    pen = S["penetration"]
    if not pen.size:
        return 0.0
    best = max(0.0, float(pen.max()))
    X = np.asarray(sol.x)
    t, j = np.asarray(sol.t), np.asarray(sol.j)
    vin = _normal_speeds(loop, X)
    from scipy.optimize import brentq
    ip, iu, iv = loop.index("plant.psi"), loop.index("plant.u_b"), loop.index("plant.v_b")
    for i, w in enumerate(loop.walls):
        c, s_ = math.cos(w.beta), math.sin(w.beta)
        turn = np.flatnonzero((vin[:-1, i] > 0.0) & (vin[1:, i] <= 0.0) & (j[:-1] == j[1:]) & (t[1:] > t[:-1])
                              & (np.maximum(pen[:-1, i], pen[1:, i]) > -1e-3))
        for k in turn:
            seg = sol.segment(int(j[k]))
            if seg.dense is None:
                continue

            def v_in(tt):
                x = seg(tt)
                cp, sp = math.cos(x[ip]), math.sin(x[ip])
                return (cp * x[iu] - sp * x[iv]) * c + (sp * x[iu] + cp * x[iv]) * s_
            try:
                tr = brentq(v_in, float(t[k]), float(t[k + 1]), xtol=1e-10)
            except ValueError:
                continue
            best = max(best, float(-dist_fn(seg(tr))[i]))
    return float(best)


def _slide_distance(loop, S, t0=None, t1=None):
    """Largest distance (m) slid along one wall while at it, between ``t0`` and ``t1``: the path
    length along the wall over the samples within ``criteria.recontact_clearance`` of it (a vessel
    bouncing along the quay is at it; the supervisor's slide abort uses the same band)."""
    best = 0.0
    band = loop.physical["criteria"]["recontact_clearance"]
    N, E, t = S["N"], S["E"], S["t"]
    dist = -S["penetration"]
    win = np.ones(t.size, dtype=bool)
    if t0 is not None:
        win &= t >= t0
    if t1 is not None:
        win &= t <= t1
    for i, w in enumerate(loop.walls):
        along = -N * math.sin(w.beta) + E * math.cos(w.beta)
        near = (dist[:, i] <= band) & win
        both = near[1:] & near[:-1]
        if both.any():
            best = max(best, float(np.abs(np.diff(along))[both].sum()))
    return best


def _full_scale(loop):
    """Length factor from the simulated vessel to full size (1 for a full-size preset)."""
    from . import registry
    try:
        preset = registry.VESSELS.get(loop.config["vessel"]["preset"])
        return float(preset.scale) / float(loop.config["scale"])
    except Exception:
        return 1.0


def _energy(loop, v):
    """Berthing energy at full scale beside the PIANC speed and (fender model) the rated energy.

    ``E = 1/2 (m + m_A,22) v^2`` with ``m + m_A,22 = M[1][1]``, the vessel model's sway mass
    including added mass (the kinetic-energy method of PIANC 2002 WG33, section 4.2, with the
    vessel's own added mass in place of a hydrodynamic mass coefficient), Froude-scaled to full
    size: speeds x sqrt(F), energies x F^4, F = full size / simulated size.
    """
    out = {"impact_speed_full_scale": None, "berthing_energy_full_scale": None,
           "pianc_berthing_speed": PIANC_BERTHING_SPEED_FULL, "fender_rated_energy_full_scale": None}
    F = _full_scale(loop)
    quay = getattr(loop.plant, "quay", None)
    if loop.physical["quay"]["model"] == "fender" and quay is not None and getattr(quay, "stiffness", None):
        from .quay import FENDER_DESIGN
        d_r = FENDER_DESIGN["deflection"]          # full scale, m
        out["fender_rated_energy_full_scale"] = 0.5 * float(quay.stiffness) * F ** 2 * d_r ** 2
    if v is None:
        return out
    m22 = float(np.asarray(loop.vessel.M)[1][1])
    out["impact_speed_full_scale"] = v * math.sqrt(F)
    out["berthing_energy_full_scale"] = 0.5 * m22 * v ** 2 * F ** 4
    return out


def _events(loop, X, t, sup, phases):
    """``hold_lost`` / ``hold_lost_time`` and ``aborted`` / ``abort_time`` / ``abort_cause``."""
    out = {"hold_lost": False, "hold_lost_time": None, "aborted": False, "abort_time": None,
           "abort_cause": None}
    name = getattr(loop, "ctrl_name", "ctrl")
    names = loop.state_names
    col = f"{name}.hold_lost"
    if col in names:
        k = np.flatnonzero(X[:, names.index(col)] > 0.5)
        if k.size:
            out["hold_lost"], out["hold_lost_time"] = True, float(t[k[0]])
    ka = phases.get("aborted")
    if ka is not None:
        k = np.flatnonzero(sup == ka)
        if k.size:
            out["aborted"], out["abort_time"] = True, float(t[k[0]])
            col = f"{name}.abort_cause"
            if col in names:
                from .supervisor import ABORT_CAUSES
                out["abort_cause"] = ABORT_CAUSES.get(int(round(X[k[0], names.index(col)])), "unknown")
    return out


def _phases(loop):
    """``{phase: mode number}`` the loop's controller declares (the thesis's when unknown)."""
    ph = getattr(loop, "phases", None)
    if ph is None:
        return {"berthed": 2, "departed": 3, **({"handover": 4} if loop.physical["unberthing"]["method"] == "UNB2"
                                                else {})}
    return dict(ph)


def _skipped(loop, phases):
    name = getattr(getattr(loop, "controller_spec", None), "name", "") or "this controller"
    out = {}
    if "berthed" not in phases:
        out["berthed"] = f"controller {name!r} declares no 'berthed' phase"
    if "departed" not in phases:
        for c in ("departed", "clear_within", "no_recontact"):
            out[c] = f"controller {name!r} declares no 'departed' phase"
    return out


def evaluate(loop, sol, m, S):
    """Apply the success criteria; return ``(success, failed_criterion, failure_text)``."""
    crit = loop.physical["criteria"]
    d_sw = loop.physical["unberthing"]["switch_distance"]
    t = S["t"]
    skip = m.get("_skipped", {})
    if sol.termination.value != "T_END":
        return False, "termination", f"the run ended with {sol.termination}: {sol.message}"
    quay = getattr(getattr(loop, "plant", None), "quay", None)
    gives_way = getattr(getattr(quay, "contact", None), "gives_way", None)     # a model may not have one
    limit = gives_way(quay) if gives_way is not None and m.get("max_penetration") is not None else None
    if limit is not None and m["max_penetration"] > limit[0]:
        return False, "quay_held", (f"the quay gave way: {m['max_penetration']:.3g} m past a wall (more than "
                                    f"{limit[0]:.3g} m): {limit[1]}")
    if "berthed" in skip:
        pass
    elif m["berthing_time"] is None:
        d_b = loop.physical['mission']['berth_switch_distance']
        if _own_penetration(loop) is None:
            return False, "berthed", (f"never within {d_b:g} m of every wall "
                                      f"(closest distances at the end: "
                                      f"{', '.join(f'{-p:.2f} m' for p in S['penetration'][-1])})")
        # this contact model (hull) reports its own distances; give the ones the berthing switch reads
        ctrl = getattr(loop, "controller", None)
        N, E, psi = S["N"][-1], S["E"][-1], S["psi"][-1]
        if getattr(ctrl, "hull", None) is not None:
            d, what = wall_distances((N, E), ctrl.walls_at(psi)), "the hull's distances"
        else:
            d, what = wall_distances((N, E), loop.walls), "the reference point's distances"
        return False, "berthed", (f"never within {d_b:g} m of every wall ({what} at the end: "
                                  f"{', '.join(f'{x:.2f} m' for x in d)})")
    elif m["first_contact_time"] is None:
        return False, "berthed", "switched to berthing but never touched the quay"
    if crit["max_impact_speed"] is not None and m["impact_speed"] is not None \
            and m["impact_speed"] > crit["max_impact_speed"]:
        return False, "max_impact_speed", (f"berthing impact at {m['impact_speed']:.3g} m/s exceeds "
                                           f"{crit['max_impact_speed']:.3g} m/s")
    if crit["max_bounce"] is not None and m["max_bounce"] is not None and m["max_bounce"] > crit["max_bounce"]:
        return False, "max_bounce", (f"not held at the quay: moved {m['max_bounce']:.3g} m off a wall before "
                                     f"departure (allowed {crit['max_bounce']:.3g} m)")
    if "departed" in skip:
        return _final_checks(crit, m)
    if m["unberthing_start"] is None:
        return False, "departed", "never departed (the run ended before the departure time)"
    if m.get("aborted"):
        return False, "aborted", (f"unberthing aborted at t = {m['abort_time']:.1f} s ({m['abort_cause']}); "
                                  f"the vessel is held by DP at a stand-off point off the quay")
    limit = m["unberthing_start"] + crit["clear_within"]
    if m["clear_time"] is None or m["clear_time"] > limit:
        k = int(np.searchsorted(t, min(limit, t[-1])))
        k = min(k, t.size - 1)
        dist = -S["penetration"][k]
        stuck = [i for i, d in enumerate(dist) if d < d_sw]
        parts = []
        for i in stuck:
            w = loop.walls[i]
            txt = f"{dist[i]:.3f} m from the {wall_label(w)}"
            if S["in_contact"][k, i]:
                # speed along the wall
                along = (-math.sin(w.beta), math.cos(w.beta))
                psi = S["psi"][k]
                vn, ve = body_to_ned_velocity(psi, S["u"][k], S["v"][k])
                txt += f", in contact and dragged along it at {abs(vn * along[0] + ve * along[1]):.3f} m/s"
            parts.append(txt)
        when = "by the end of the run" if limit >= t[-1] else f"{crit['clear_within']:g} s after departure"
        return False, "clear_within", (f"not clear of every wall by {d_sw:g} m {when}: " + "; ".join(parts))
    if crit["no_recontact"] and m["recontact"]:
        return False, "no_recontact", (f"re-contact with the quay at t = {m.get('recontact_time', float('nan')):.1f} s "
                                       f"(normal speed {m['recontact_speed']:.3g} m/s) after leaving it")
    return _final_checks(crit, m)


def _final_checks(crit, m):
    if crit["max_final_error"] is not None and m["final_pose_error"] > crit["max_final_error"]:
        return False, "max_final_error", (f"final position {m['final_pose_error']:.3g} m from the set-point "
                                          f"(allowed {crit['max_final_error']:.3g} m)")
    return True, None, None
