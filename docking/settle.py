"""When is a run's verdict settled? A terminal condition for :func:`hybrid.solve` (``stop=``).

``docking.run(..., stop_when="settled")`` ends a run as soon as the outcome of the success
criteria of :func:`docking.metrics.evaluate` can no longer change, instead of simulating to
``sim.t_end``. The rule reads the criteria as ``evaluate`` defines them (it does not change
what any criterion means); it only decides *when* each one is decided:

=====================  ===========================================================================
criterion              decided
=====================  ===========================================================================
termination            assumed to pass: a stopped run is judged as if it went on to ``t_end``
                       normally (a numerical failure after the stop is not seen)
berthed                passes once the berthed phase was reached and a wall was touched
max_impact_speed,      at departure (both look only at the quay phase); their value is read by
max_bounce             ``evaluate`` from the run itself, so the rule treats them as "decided"
departed               passes at departure; never fails before ``t_end``
aborted                fails at the jump into the controller's ``aborted`` phase (the thesis
                       supervisor's safe abort: ``evaluate`` then reports ``aborted`` whatever
                       follows); passes only at ``t_end``
clear_within           passes at the first sample after departure clear of every wall by
                       ``unberthing.switch_distance``; fails at the first sample later than
                       ``departure + criteria.clear_within`` that is not (the crossing, if any,
                       then lies beyond the limit)
no_recontact           fails at a contact with a wall after having been ``criteria.recontact_clearance``
                       from it since departure; passes only at ``t_end`` (unless switched off)
max_final_error        only at ``t_end`` (unless switched off)
=====================  ===========================================================================

``evaluate`` reports the first failed criterion in this order, and an envelope operation
(:mod:`docking.envelope.operations`) counts only the criteria it judges: the verdict is
settled when, walking the list in order with the undecided pre-departure criteria taken as
passing, one reaches a decided failure, or the end, or only criteria that are not judged.
Samples are the solver's step ends and jumps, the same samples ``docking.metrics`` reads, so
the decisions are made on the arc the full run would have produced (stopping does not change
the integration before the stop).

What differs from a full run: ``termination`` is ``STOPPED`` and the metrics that look at the
end of the run (``final_pose_error``, ``final_heading_error``, ``max_thrust_utilisation``,
``max_penetration``) are those of the stopped run.
"""

from __future__ import annotations

from .metrics import CRITERIA

__all__ = ["CRITERIA", "settled_stop"]


def settled_stop(loop, judged=None, *, keep_contacts=False):
    """A ``stop(x, t, j)`` callable for :func:`hybrid.solve` that is true once the verdict is settled.

    Parameters
    ----------
    loop : docking.closed_loop.ClosedLoop
        The built closed loop (its walls, phases and ``criteria`` table are read).
    judged : iterable of str, optional
        The criteria that count (an envelope operation's ``judged``); default all of
        :data:`CRITERIA`, i.e. the verdict of ``docking run``.
    keep_contacts : bool
        Keep the plant's contact outputs the rule computes, in ``stop.contacts``
        (``{plant state bytes: Plant.contact(state)}``), for
        :meth:`docking.closed_loop.ClosedLoop.signals` to reuse at the same samples (one entry
        per sample after departure: for a branched run's continuation, not for long runs).

    Returns
    -------
    callable or None
        ``stop(x, t, j)``, with ``stop.get_state()`` (a copy of what it has seen) and
        ``stop.set_state(state)`` (continue from such a copy: a rule fed a prefix once serves
        every run that continues that prefix). None where the rule cannot decide anything early (the controller declares no
        ``departed`` phase): run to ``t_end``.
    """
    judged = set(CRITERIA if judged is None else judged)
    unknown = judged - set(CRITERIA)
    if unknown:
        raise ValueError(f"judged must name criteria among {', '.join(CRITERIA)}, got {sorted(unknown)}")
    phases = dict(getattr(loop, "phases", None) or {})
    spec = getattr(loop, "controller_spec", None)
    if "departed" not in phases or "berthed" not in phases or spec is None or spec.mode_state is None:
        return None
    k_berth, k_dep = phases["berthed"], phases["departed"]
    k_abort = phases.get("aborted")
    phys = loop.physical
    crit = phys["criteria"]
    d_sw = float(phys["unberthing"]["switch_distance"])
    clear_at = d_sw - 1e-9                  # a wall is cleared at -penetration >= this
    clear_within = float(crit["clear_within"])
    clearance = float(crit["recontact_clearance"])
    no_recontact = bool(crit["no_recontact"])
    final_off = crit["max_final_error"] is None
    ps = loop.plant_slice
    plant = loop.plant
    mode_col = loop.index(f"{loop.ctrl_name}.{spec.mode_state}")
    nw = len(loop.walls)

    # the criteria in evaluate's order: (name, judged, any later one judged)
    walk = tuple((name, name in judged, any(c in judged for c in CRITERIA[i + 1:]))
                 for i, name in enumerate(CRITERIA))
    seen = {} if keep_contacts else None
    st = {"berthed": False, "touched": False, "t_dep": None, "clear": None, "away": [False] * nw,
          "recontact": False, "aborted": False}

    def decided(name):
        """'pass', 'fail', or None (undecided); pre-departure criteria count as 'pass' once decided."""
        if name in ("termination", "quay_held"):
            return "pass"                  # judged on the run as it ended (a stopped run: as stopped)
        if name == "berthed":
            return "pass" if st["berthed"] and st["touched"] else None
        if name in ("max_impact_speed", "max_bounce", "departed"):
            return "pass" if st["t_dep"] is not None else None
        if name == "aborted":
            return "fail" if st["aborted"] else None
        if name == "clear_within":
            return st["clear"]
        if name == "no_recontact":
            if not no_recontact:
                return "pass"
            return "fail" if st["recontact"] else None
        if name == "max_final_error":
            return "pass" if final_off else None
        return None

    def stop(x, t, j):
        mode = int(round(x[mode_col]))
        if mode >= k_berth:
            st["berthed"] = True
        if st["t_dep"] is None and mode >= k_dep:
            st["t_dep"] = t
        if k_abort is not None and mode == k_abort:
            st["aborted"] = True
        t_dep = st["t_dep"]
        if st["touched"] and t_dep is None:
            return False            # at the quay: nothing is decided before departure
        xp = x[ps]
        contacts = plant.contact(xp.tolist())
        if seen is not None:
            seen[xp.tobytes()] = contacts
        if any(o.in_contact for o in contacts):
            st["touched"] = True
        if t_dep is not None:
            if st["clear"] is None:
                if all(-o.penetration >= clear_at for o in contacts):
                    st["clear"] = "pass"
                elif t > t_dep + clear_within:
                    st["clear"] = "fail"
            if no_recontact and not st["recontact"]:
                away = st["away"]
                for i, o in enumerate(contacts):
                    if away[i] and o.in_contact:
                        st["recontact"] = True
                    if -o.penetration >= clearance:
                        away[i] = True
        for name, is_judged, judged_later in walk:
            d = decided(name)
            if d == "fail":
                return True
            if d is None:
                # an undecided criterion that is not judged matters only through later judged ones
                return not (is_judged or judged_later)
        return True

    def get_state():
        """A copy of what the rule has seen so far (a dict; feed it to ``set_state``)."""
        return {k: (list(v) if isinstance(v, list) else v) for k, v in st.items()}

    def set_state(state):
        """Continue from ``get_state()`` of a rule fed the same samples (a copy is taken)."""
        if set(state) != set(st) or len(state["away"]) != nw:
            raise ValueError(f"state must be a settled_stop state with keys {sorted(st)} "
                             f"and {nw} wall flag(s), got keys {sorted(state)}")
        st.update({k: (list(v) if isinstance(v, list) else v) for k, v in state.items()})

    stop.get_state, stop.set_state = get_state, set_state
    stop.contacts = seen
    return stop


def judged_solution(sol):
    """``sol``, or for a run the settled stop ended (STOPPED) a view judged as ended normally."""
    return _AsEnded(sol) if str(sol.termination) == "STOPPED" else sol


class _AsEnded:
    """A view of a stopped solution that ``docking.metrics.evaluate`` judges as ended normally."""

    def __init__(self, sol):
        self._sol = sol

    def __getattr__(self, name):
        if name == "termination":
            from hybrid.solution import TerminationCause
            return TerminationCause.T_END
        return getattr(self._sol, name)
