"""Operations (what success means) and the verdict of one run for an operation."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..errors import ConfigError
from ..metrics import CRITERIA


#: Design berthing velocity, full scale, good/sheltered conditions (PIANC WG33 2002, Brolsma
#: curves: 0.10-0.15 m/s); the upper end is the default criterion, Froude-scaled to the model.
PIANC_BERTHING_SPEED_FULL = 0.15



@dataclass(frozen=True)
class Operation:
    """What success of an operation means, in terms of docking.metrics.evaluate.

    ``judged``: the criteria that count, among :data:`docking.metrics.CRITERIA` (a run whose
    first failed criterion is any other one succeeded at this operation: evaluate checks the
    criteria in order, so every judged one before it passed and the later ones are outside
    the operation); ``defaults``: overrides applied first (the user's ``fixed`` overrides win);
    ``forced``: overrides applied last (criteria switched off because evaluate checks them
    *before* the judged ones and would hide a judged failure).
    """

    name: str
    judged: tuple
    description: str
    defaults: dict = field(default_factory=dict)
    forced: dict = field(default_factory=dict)


#: What success means per operation (berthing, holding, unberthing, mission): the criteria judged,
#: and the scenario keys the operation sets (docs/envelopes.md, *What "succeeds" means*).
OPERATIONS = {
    "berthing": Operation(
        "berthing", ("termination", "quay_held", "berthed", "max_impact_speed"),
        "berthed (within berth_switch_distance of every wall and touching the quay) with every "
        "impact slower than criteria.max_impact_speed; wind from t = 0 (wind.onset = 0)",
        defaults={"wind.onset": 0.0}),
    "holding": Operation(
        "holding", ("termination", "quay_held", "berthed", "max_bounce", "departed"),
        "held at the quay until departure: never more than criteria.max_bounce off a wall it "
        "touched, with the wind switched on during the quay phase (wind.onset, thesis: 180 s)",
        forced={"criteria.max_impact_speed": "none"}),
    "unberthing": Operation(
        "unberthing", ("termination", "quay_held", "berthed", "departed", "aborted", "clear_within", "no_recontact",
                       "max_final_error"),
        "departed and not aborted, clear of every wall by unberthing.switch_distance within "
        "criteria.clear_within seconds, and no re-contact after leaving a wall by "
        "criteria.recontact_clearance; the quay phase is not judged (criteria.max_bounce off)",
        forced={"criteria.max_impact_speed": "none", "criteria.max_bounce": "none"}),
    "mission": Operation(
        "mission", CRITERIA, "every criterion of the scenario's [criteria] table, as docking run judges it"),
}


def berthing_speed_limit(base):
    """Default ``criteria.max_impact_speed`` for a base scenario: PIANC 0.15 m/s full scale,
    Froude-scaled to the vessel preset's scale (written value: it is scaled again by ``scale``)."""
    from ..closed_loop import PRESET_SCALE
    from ..scenario import load
    cfg = load(base)
    return PIANC_BERTHING_SPEED_FULL / math.sqrt(PRESET_SCALE[cfg["vessel"]["preset"]])


def operation_overrides(operation, base, fixed=None):
    """``(defaults, forced)`` override dicts of an operation for a base scenario."""
    op = _operation(operation)
    defaults = dict(op.defaults)
    if op.name == "berthing":
        defaults["criteria.max_impact_speed"] = round(berthing_speed_limit(base), 6)
    return defaults, dict(op.forced)


def _operation(operation):
    if isinstance(operation, Operation):
        return operation
    if operation not in OPERATIONS:
        raise ConfigError("operation", f"must be one of {', '.join(OPERATIONS)}, got {operation!r}")
    return OPERATIONS[operation]



def _op_verdict(row, judged):
    """``(success, criterion, text)`` of one database row for an operation."""
    if row is None:
        return False, "missing", "no result in the database"
    if row["status"] == "error":
        return False, f"error:{row.get('error_type')}", row.get("error")
    res = row.get("result") or {}
    if res.get("success"):
        return True, None, None
    crit = res.get("failed_criterion") or row.get("failure") or "unknown"
    if crit not in judged and crit in CRITERIA:
        # failed after every judged criterion passed (e.g. holding: an abort after the departure)
        return True, None, None
    return False, crit, res.get("failure") or row.get("failure")


