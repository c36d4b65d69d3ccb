"""The typed scenario schema: every scenario key declared once.

Each :class:`Key` states the key's type, unit, allowed range (with the reason where the range is a
physical-plausibility bound rather than a mathematical one), Froude dimension, default and source.
Everything that knows about scenario keys reads it from :data:`KEYS`:

* validation (:func:`check_value` per key, :func:`check_config` for the cross-field checks),
* Froude scaling (:func:`docking.scenario.scaled` uses :attr:`Key.dim`),
* the generated reference ``docs/scenario-keys.md`` (:func:`markdown`) and ``docking keys [TABLE]``,
* the defaults (:func:`defaults`).

Choice lists that have an owner (vessel presets, contact models, unberthing methods, controllers)
are read from :mod:`docking.registry` when a value is checked, never copied here.

Froude dimension: the exponent of the scale factor lambda in the key's unit (length 1, time and
speed 1/2, force 3, moment 4, rad/s -1/2, angles and ratios 0); a tuple gives one exponent per
entry of a list value.

Bounds that exist to keep a run finite in time and memory (``sim.t_end``, ``sim.max_step``, the gust
grid) are decided from the inputs before anything is built, and each message says what to set.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

from .errors import ConfigError

__all__ = ["Key", "KEYS", "SCHEMA", "TABLES", "defaults", "check_value", "check_config", "describe",
           "markdown", "NONE_WORDS", "T_END_CAP", "T_END_CAP_LONG", "MAX_STEPS", "show_value"]

NONE_WORDS = ("none", "off", "null")

#: Longest run accepted without ``sim.allow_long = true``, s as written (the cost of a run is
#: scale invariant under Froude scaling, so the cap is on the written value): 9x the thesis's 400 s.
T_END_CAP = 3600.0
#: Longest run accepted with ``sim.allow_long = true``, s as written.
T_END_CAP_LONG = 1.0e6
#: Fastest current accepted, m/s full scale (``current.speed`` is written at the vessel's scale, so
#: its limit is this / sqrt(model scale)). Assumed: beyond any tidal current at a quay (harbour
#: currents are below 2 m/s; the world's strongest tidal races reach 5-10 m/s in open sounds).
MAX_CURRENT_FULL_SCALE = 5.0
#: Most solver steps a run may be forced to take by ``sim.max_step`` (t_end / max_step).
MAX_STEPS = 50_000
#: Largest gust grid (samples) the wind model builds (docking/wind.py, ``_MAX_GRID``).
MAX_GUST_GRID = 20_000_000

_POS_REASON = ("assumed: 100 km spans any harbour approach; beyond it the run is a transit, not a "
               "docking, and values like 1e300 overflow the contact guards")
_ANGLE_REASON = "one turn either way (wrap larger angles)"
_TIME_REASON = "assumed: beyond any run (sim.t_end is capped at 1e6 s)"
_FORCE_REASON = "assumed: 1e9 N is beyond any ship's thrusters"
_DIST_REASON = "assumed: beyond any quay clearance (100 km)"
_OMEGA_REASON = ("assumed: far above the thesis-scale tuning (0.04-0.3 rad/s) and the thrusters' lag "
                 "bandwidth (1/0.5 s = 2 rad/s), a faster loop only saturates, and omega^2 gains would overflow")


@dataclass(frozen=True)
class Key:
    """One scenario key.

    Parameters
    ----------
    name : str
        Dotted key, ``table.key`` (or a top-level ``key``).
    kind : str
        ``"float"``, ``"int"``, ``"bool"``, ``"str"``, ``"choice"``, ``"vector"`` (``n`` floats),
        ``"angles"`` (1 to 8 floats), ``"floats"`` (1 to ``n`` floats), ``"float_or_3"`` (one float
        or 3), ``"controller"``, ``"points"`` (a list of at least 2 ``[N, E]`` pairs).
    default
        Value when the scenario does not give one (``None``: "none", the model's own default).
    unit : str
        SI unit of a number as written in the file (angles in degrees).
    doc : str
        What the key means.
    source : str
        Thesis equation/table, paper, or "assumed, because ...".
    lo, hi : float
        Allowed range of each number (``lo_open``/``hi_open`` exclude the end).
    reason : str
        Why the range is what it is, where it is a plausibility bound.
    dim : float, tuple or None
        Froude dimension (exponent of lambda); None: not scaled.
    n : int
        Number of entries of a ``"vector"`` (most entries of ``"floats"``).
    optional : bool
        ``"none"`` (or ``None``) is allowed.
    choices : tuple or callable
        Allowed values of a ``"choice"``; a callable returns them (a registry's ``names``).
    """

    name: str
    kind: str
    default: object
    unit: str = ""
    doc: str = ""
    source: str = ""
    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False
    reason: str = ""
    dim: object = None
    n: int = 0
    optional: bool = False
    choices: object = field(default=(), compare=False)
    allowed: str = ""

    @property
    def table(self):
        return self.name.split(".")[0] if "." in self.name else ""

    def allowed_choices(self):
        c = self.choices
        return tuple(c() if callable(c) else c)


def _reg(name):
    def names():
        from . import registry
        return getattr(registry, name).names()
    names.__qualname__ = f"docking.registry.{name}.names"
    names.registry = name          # the check accepts the registry's "package.module:attribute" references
    return names


def _k(*a, **kw):
    return Key(*a, **kw)


KEYS = (
    _k("name", "str", "custom", doc="scenario name, shown by `docking list` (default: the file's name)",
       source="-"),
    _k("description", "str", "", doc="one line shown by `docking list`", source="-"),
    _k("scale", "float", 1.0, "", "Froude scale factor lambda applied to the whole scenario (lengths x lambda, "
       "times and speeds x sqrt(lambda), forces x lambda^3); 1 = as written",
       "Froude similarity (thesis appendix B: CS3 is a 1:30 model)", lo=1e-3, hi=1e4,
       reason="the vessel must stay between full size and 1:1000 (the wind model's range); the exact "
              "limits depend on vessel.preset",
       allowed="[m/1000, m], m = the preset's model scale (cs3: [0.03, 30])"),
    _k("vessel.preset", "choice", "cs3", "", "vessel model (parameters, thrusters, windage, length scale)",
       "thesis appendix B (cs3); Skjetne et al. 2004 (cybership2); cs3 x 30 (psv)", choices=_reg("VESSELS")),
    _k("thrusters.tau_max", "vector", None, "N, N, N m", "thrust limits per DOF (default: the preset's, cs3 "
       "[10, 10, 12])", "thesis 5.1.1", lo=0.0, hi=1e9, lo_open=True, reason=_FORCE_REASON, dim=(3, 3, 4), n=3,
       optional=True),
    _k("thrusters.time_constant", "float", 0.5, "s", "first-order thruster lag", "thesis 5.2", lo=1e-2, hi=1e3,
       reason="assumed: below 10 ms no thruster responds and the flow becomes stiff; above 1000 s the "
              "thrusters never act", dim=0.5),
    _k("quay.position", "vector", [3.0, 5.0], "m", "a point [N, E] on every wall", "thesis 5.2", lo=-1e5,
       hi=1e5, reason=_POS_REASON, dim=1, n=2),
    _k("quay.beta", "angles", [0.0, 90.0], "deg", "wall angles: the direction into each wall (1 to 8 walls)",
       "thesis 2.8, 5.2", lo=-360.0, hi=360.0, reason=_ANGLE_REASON),
    _k("quay.model", "choice", "step", "", "contact model (hull: the quay acts on the hull outline, with "
       "fenders, friction with stiction and finite walls)", "thesis 2.8-2.10 (step); rigid, fender and hull: "
       "ours (docking/quay.py, docking/contact/hull.py)", choices=_reg("CONTACT_MODELS")),
    _k("quay.restitution", "float", 0.5, "", "rigid: coefficient of restitution e",
       "assumed: 0.5, a rubber-fendered impact", lo=0.0, hi=1.0),
    _k("quay.corner_hold", "float", 1e-3, "", "step, rigid: the corner rule's threshold, the smallest corner "
       "coupling kappa (the squared cosine of the angle between the walls' normals in the kinetic metric) at which "
       "an arrival that would knock the vessel off a held wall at creeping speed holds both walls; 1: off",
       "assumed: 1e-3 lies between the thesis corners (kappa <= 2.6e-4) and the onshore-wind corner that ended "
       "ZENO (0.023); docking/contact/__init__.py CORNER_COUPLING", lo=0.0, hi=1.0),
    _k("quay.friction", "float", 0.0, "", "rigid, hull: Coulomb (kinetic) friction coefficient mu along the wall",
       "thesis 5.1.4 (no friction); hull-fender values 0.2-0.3 for rubber on steel, PIANC 2002 4.4", lo=0.0,
       hi=10.0, reason="assumed: fender friction is below 1; 10 leaves room for exaggeration"),
    _k("quay.friction_static", "float", None, "", "hull: static friction coefficient mu_s >= quay.friction "
       "(stiction); none: equal to quay.friction", "Karnopp (1985) stick-slip model; value assumed",
       lo=0.0, hi=10.0, reason="as quay.friction", optional=True),
    _k("quay.stiffness", "float", None, "N/m", "fender: linear stiffness (hull: per fender; default: the "
       "model's, docking/quay.py)", "docking/quay.py", lo=0.0, hi=1e12, lo_open=True,
       reason="the contact oscillation sqrt(k/m) must also stay <= 100 rad/s (a check across keys)",
       dim=2, optional=True),
    _k("quay.damping", "float", None, "N s/m", "fender: linear damping (hull: per fender; default: the model's)",
       "docking/quay.py", lo=0.0, hi=1e12,
       reason="the contact decay rate c/m must also stay <= 1000 1/s (a check across keys)", dim=2.5, optional=True),
    _k("quay.length", "floats", None, "m", "hull: length of each wall (one for all, or one per wall); a single "
       "wall is centred on quay.position, the walls of a corner run from it; none: endless walls",
       "thesis 5.2 (endless walls); ours", lo=0.0, hi=1e5, lo_open=True, reason=_DIST_REASON, dim=1, n=8,
       optional=True),
    _k("quay.fenders", "floats", None, "m", "hull: fender positions along each wall, from quay.position "
       "towards the wall's far end (a single or endless wall: along (-sin beta, cos beta)); none: one every "
       "quay.fender_spacing", "PIANC 2002 (WG33) 4.4: discrete fenders along the berth", lo=-1e5, hi=1e5,
       reason=_DIST_REASON, dim=1, n=64, optional=True),
    _k("quay.fender_spacing", "float", None, "m", "hull: fender pitch when quay.fenders is none; none: 0.15 L_oa; "
       "at least L_oa / 64 (at most 64 fenders along the hull, as quay.fenders)",
       "PIANC 2002 (WG33) 4.4 rule of thumb: fender pitch <= 0.15 L_oa (verify)", lo=0.0, hi=1e5,
       lo_open=True, reason=_DIST_REASON, dim=1, optional=True),
    _k("quay.fender_projection", "float", None, "m", "hull: distance from the fender faces (the wall line) back "
       "to the solid quay face; a hull point past it meets the quay itself; none: twice the design deflection "
       "(a fender rated at 50 % deflection)", "assumed, because no fender data exist for the thesis's quay "
       "(docking/quay.py FENDER_DESIGN)", lo=0.0, hi=1e5, lo_open=True, reason=_DIST_REASON, dim=1, optional=True),
    _k("start.pose", "vector", [0.0, 0.0, 0.0], "m, m, deg", "initial pose [N, E, heading]; on the open side "
       "of every wall", "thesis 5.2", lo=-1e5, hi=1e5, reason=_POS_REASON + "; the heading within +-360 deg",
       dim=(1, 1, 0), n=3, allowed="N, E in [-1e5, 1e5] m; heading in [-360, 360] deg"),
    _k("start.velocity", "vector", [0.0, 0.0, 0.0], "m/s, m/s, deg/s", "initial body velocity [u, v, r]",
       "thesis 5.2 (at rest)", lo=-100.0, hi=100.0,
       reason="assumed: 100 m/s (and deg/s) is beyond any vessel", dim=(0.5, 0.5, -0.5), n=3),
    _k("mission.berth", "vector", [3.0, 5.0, 90.0], "m, m, deg", "berth set-point [N, E, heading]",
       "thesis 5.2", lo=-1e5, hi=1e5, reason=_POS_REASON + "; the heading within +-360 deg", dim=(1, 1, 0), n=3,
       allowed="N, E in [-1e5, 1e5] m; heading in [-360, 360] deg"),
    _k("mission.final", "vector", [0.0, 0.0, 180.0], "m, m, deg", "final set-point after unberthing",
       "thesis 5.2", lo=-1e5, hi=1e5, reason=_POS_REASON + "; the heading within +-360 deg", dim=(1, 1, 0), n=3,
       allowed="N, E in [-1e5, 1e5] m; heading in [-360, 360] deg"),
    _k("mission.berth_switch_distance", "float", 0.5, "m", "distance from every wall at which DP hands over "
       "to berthing", "thesis Table 5.1", lo=0.0, hi=1e5, lo_open=True, reason=_DIST_REASON, dim=1),
    _k("mission.quay_time", "float", 100.0, "s", "time at the quay before departure", "thesis Table 5.1",
       lo=0.0, hi=1e6, reason=_TIME_REASON, dim=0.5),
    _k("mission.departure_time", "float", None, "s", "absolute time of an external departure signal; none: "
       "use quay_time", "thesis 4.4 (the supervisor's departure signal)", lo=0.0, hi=1e6, reason=_TIME_REASON, dim=0.5,
       optional=True),
    _k("berthing.bias", "float", None, "N", "b_max: the berthing bias force per wall; none: the thesis's 10 % "
       "of the vessel's maximum force towards each wall, from thrusters.tau_max (1 N for the cs3)",
       "thesis (4.4), 4.2.2 (10 % of the maximum force)", lo=0.0, hi=1e9, reason=_FORCE_REASON, dim=3,
       optional=True),
    _k("berthing.bias_clock", "choice", "arrival", "", "where t of the bias ramp (4.4) starts: arrival = the "
       "first time the measured position is at a wall (thesis: \"t is reset to 0 when the vessel is at "
       "quay\"); switch = the berthing switch (ours before issue 10)", "thesis 4.2.2, (4.4)",
       choices=("arrival", "switch")),
    _k("berthing.ramp_time", "float", 10.0, "s", "T of the bias ramp (4.4)",
       "ours: the thesis gives no T; 10 s is 20 thruster time constants (no step on the actuators) and "
       "short beside the 100 s at the quay", lo=0.0, hi=1e6, lo_open=True, reason=_TIME_REASON, dim=0.5),
    _k("berthing.hold", "bool", True, "", "at the quay, counter the change of the estimated environmental "
       "load since the berthing switch (the components pushing onto a wall left out) and report "
       "hold_lost when that needs more than the thrust limit", "ours (issue 10): the thesis's constant "
       "force (4.3) holds only loads below the bias"),
    _k("unberthing.method", "choice", "UNB1", "", "unberthing method", "thesis (4.7)-(4.8)",
       choices=_reg("UNBERTHING_METHODS")),
    _k("unberthing.reset_distance", "float", None, "m", "reference reset at departure; none: no reset",
       "thesis section 4.3 (reset of the reference model), Table 5.1", lo=0.0, hi=1e5, reason=_DIST_REASON, dim=1, optional=True),
    _k("unberthing.switch", "choice", "SW1", "", "UNB2 hand-over rule to DP", "thesis 4.4, 5.1.3",
       choices=("SW1", "SW2")),
    _k("unberthing.switch_distance", "float", 0.5, "m", "distance from the walls at which UNB2 hands over",
       "thesis Table 5.1", lo=0.0, hi=1e5, lo_open=True, reason=_DIST_REASON, dim=1),
    _k("unberthing.wind_feedforward", "bool", False, "", "wind feed-forward in UNB2 (4.9)", "thesis (4.9)-(4.10)"),
    _k("unberthing.feedforward_accuracy", "float", 1.0, "", "factor on the true wind load read by the "
       "feed-forward (1 = exact)", "thesis 5.1.4", lo=0.0, hi=10.0,
       reason="assumed: a reading 10x the true load is beyond any anemometer error"),
    _k("unberthing.feedforward_bias", "vector", [0.0, 0.0, 0.0], "N, N, N m", "constant error of the wind "
       "reading", "assumed: 0 (the thesis's reading is exact)", lo=-1e9, hi=1e9, reason=_FORCE_REASON,
       dim=(3, 3, 4), n=3),
    _k("unberthing.reset_from", "choice", "pose", "", "reset target: reset_distance further off every wall "
       "than the actual pose at departure (pose), or the fixed point reset_distance from the walls (quay, "
       "the thesis's secondary reference model)", "thesis 4.3 (a path depending on the actual position "
       "would be advantageous)", choices=("pose", "quay")),
    _k("unberthing.keep_compensation", "bool", True, "", "UNB2 reverses only the push of the berthing force "
       "and keeps the compensation of the load at berthing, -(tau_b + w_b) - w_b; false: the literal "
       "-tau_b (4.8)", "thesis 4.5 (\"the ability of unberthing in the same weather\")"),
    _k("unberthing.adaptive_reset", "bool", False, "", "choose the UNB1 reset distance from the wind load at "
       "departure (UNB1 only)", "ours, after thesis 6.2"),
    _k("unberthing.turn", "choice", "at_departure", "", "when the set-point heading turns to mission.final's: "
       "at departure (the thesis), or when_clear, once every wall is cleared by unberthing.switch_distance "
       "(until then it keeps the heading of the departure)", "thesis 4.3 (at departure); ours: when_clear, "
       "for a hull, whose stern swings onto the quay when the vessel turns at a corner berth",
       choices=("at_departure", "when_clear")),
    _k("abort.enabled", "bool", True, "", "abort a failing unberthing to DP at a stand-off point (the last "
       "mode)", "ours (issue 10; the thesis has no abort)"),
    _k("abort.recontact_speed", "float", 0.01, "m/s", "after departure, abort when the vessel heads into a "
       "wall this fast and would reach it within abort.lookahead", "ours: 0.055 m/s full scale at 1:30, "
       "below the thesis berthing's impact (an unberthing must not hit harder than the berthing)",
       lo=0.0, hi=100.0, lo_open=True, reason="assumed: beyond any vessel", dim=0.5),
    _k("abort.lookahead", "float", 2.0, "s", "time to contact within which a fast approach aborts",
       "ours: 4 thruster time constants, the time the DP needs to act", lo=0.0, hi=1e6, reason=_TIME_REASON,
       dim=0.5),
    _k("abort.slide_distance", "float", 0.5, "m", "after departure, abort when the vessel has slid this far "
       "along a wall it touches (within criteria.recontact_clearance of it)", "ours: 15 m full scale at 1:30; "
       "above the 0.36 m the thesis's successful UNB2 runs slide along the north wall while leaving it in y",
       lo=0.0, hi=1e5, lo_open=True, reason=_DIST_REASON, dim=1),
    _k("abort.clear_within", "float", 60.0, "s", "abort when not unberthing.switch_distance clear of every "
       "wall this long after departure", "ours: as criteria.clear_within", lo=0.0, hi=1e6, lo_open=True,
       reason=_TIME_REASON, dim=0.5),
    _k("abort.standoff", "float", 1.0, "m", "the safe mode holds DP at the pose at abort moved this far off "
       "every wall", "ours: twice the thesis's 0.5 m switch distances", lo=0.0, hi=1e5, lo_open=True,
       reason=_DIST_REASON, dim=1),
    _k("wind.speed", "float", 0.0, "m/s", "U10, the 1-hour mean wind at 10 m, at the vessel's scale (thesis "
       "S2: 2.7)", "thesis 5.2", lo=0.0, hi=math.inf,
       reason="60 m/s full scale (beyond any storm), i.e. 60/sqrt(model scale) as written: 10.95 m/s for "
              "the 1:30 cs3", dim=0.5, allowed="[0, 60/sqrt(model scale)] (cs3: [0, 10.95])"),
    _k("wind.direction_from", "float", 180.0, "deg", "where the wind comes from (180 = south)", "thesis 5.2",
       lo=-360.0, hi=360.0, reason=_ANGLE_REASON),
    _k("wind.onset", "float", 180.0, "s", "time the wind steps on", "thesis 5.2", lo=0.0, hi=1e6,
       reason=_TIME_REASON, dim=0.5),
    _k("wind.spectrum", "choice", "none", "", "gusts: none, or the NORSOK (Frøya) spectrum",
       "thesis (no gusts); NORSOK N-003 / DNV-RP-C205 2.3.2.14", choices=("none", "norsok")),
    _k("wind.seed", "int", 0, "", "seed of the gust phases (and the sensor noise)", "-", lo=0, hi=2**63 - 1),
    _k("wind.f_max", "float", 0.2, "Hz", "highest gust frequency, full scale; the gust grid is 0.2/f_max s",
       "assumed: 0.2 Hz (periods down to 5 s) is beyond the vessel's low-frequency response (time "
       "constants 10-77 s full scale) and keeps 82 % of the Frøya variance at U10 = 14.8 m/s",
       lo=1e-6, hi=5.0, reason="with gusts, one gust period must also fit in the run (a check across keys)"),
    _k("wind.shelter_height", "float", 0.0, "m", "height of the quay structure above the water (warehouses, "
       "walls) that shelters a vessel downwind of it; 0: no shelter", "wake form: Counihan, Hunt & Jackson "
       "(1974), J. Fluid Mech. 64:529 (deficit ~ H/x); constants assumed (docking/wind.py shelter_factor)",
       lo=0.0, hi=1e3, reason="assumed: no quay building is higher than 1 km", dim=1),
    _k("current.speed", "float", 0.0, "m/s", "constant current, at the vessel's scale",
       "assumed: 0 (the thesis has none)", lo=0.0, hi=math.inf,
       reason="assumed: 5 m/s full scale is beyond any tidal current at a quay, i.e. 5/sqrt(model scale) "
              "as written: 0.913 m/s for the 1:30 cs3", dim=0.5,
       allowed="[0, 5/sqrt(model scale)] (cs3: [0, 0.913])"),
    _k("current.direction_to", "float", 0.0, "deg", "where the current flows to (0 = north)",
       "oceanographic convention (Fossen 2021, 10.3)",
       lo=-360.0, hi=360.0, reason=_ANGLE_REASON),
    _k("current.wall_decay", "float", None, "m", "near a wall the current turns along it: its component into "
       "the wall is scaled by 1 - exp(-d / wall_decay), d the distance from the wall; none: uniform current",
       "no-flux condition at an impermeable wall; the exponential profile and its length are assumed",
       lo=0.0, hi=1e5, lo_open=True, reason=_DIST_REASON, dim=1, optional=True),
    _k("control.controller", "controller", "thesis", "", "the controller: a registered name or a "
       "\"package.module:attribute\" factory", "docs/design.md"),
    _k("control.dp_omega", "float", 0.3, "rad/s", "DP closed-loop bandwidth",
       "ours: docs/thesis-notes.md §7 (the thesis gives no gains)", lo=0.0, hi=10.0, lo_open=True,
       reason=_OMEGA_REASON, dim=-0.5),
    _k("control.dp_zeta", "float", 1.0, "", "DP relative damping", "ours: docs/thesis-notes.md §7", lo=0.0,
       hi=10.0, lo_open=True),
    _k("control.ref_omega", "float_or_3", [0.04, 0.04, 0.08], "rad/s", "reference-model omega per DOF "
       "(N, E, psi), or one for all", "ours: berths at ~133 s, docs/thesis-notes.md §7", lo=0.0, hi=10.0,
       lo_open=True, reason=_OMEGA_REASON, dim=-0.5),
    _k("control.ref_zeta", "float", 1.0, "", "reference-model relative damping", "ours: critically damped, "
       "docs/thesis-notes.md §1.3", lo=0.0, hi=10.0, lo_open=True),
    _k("control.observer", "bool", False, "", "run the controller on the passive observer's estimates "
       "instead of the true states", "Fossen & Strand 1999 (the thesis uses ideal states)"),
    _k("sim.allow_long", "bool", False, "", f"accept sim.t_end beyond {T_END_CAP:g} s", "-"),
    _k("sim.t_end", "float", 400.0, "s", "simulated time", "thesis 5.2", lo=0.0, hi=T_END_CAP_LONG,
       lo_open=True, reason=f"bounds the run's time and memory: at most {T_END_CAP:g} s unless "
                            f"sim.allow_long = true (then {T_END_CAP_LONG:g} s)", dim=0.5,
       allowed=f"(0, {T_END_CAP:g}], or (0, {T_END_CAP_LONG:g}] with sim.allow_long"),
    _k("sim.rtol", "float", 1e-5, "", "solver relative tolerance", "assumed: the thesis scenarios' metrics are "
       "stored at this tolerance (tests/docking/data/thesis_metrics.json)", lo=1e-13, hi=1e-2),
    _k("sim.atol", "float", 1e-7, "", "solver absolute tolerance", "assumed, as sim.rtol", lo=1e-15, hi=1e-2),
    _k("sim.max_step", "float", 2.0, "s", "largest solver step", "assumed: 2 s is short beside the reference "
       "model's time constants (1/0.08 rad/s = 12.5 s)", lo=0.0, hi=1e6, lo_open=True,
       reason=f"also at least sim.t_end/{MAX_STEPS:,}: bounds the run's steps", dim=0.5),
    _k("sim.method", "choice", "RK45", "", "scipy ODE method", "scipy.integrate.solve_ivp",
       choices=("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")),
    _k("criteria.clear_within", "float", 60.0, "s", "unberthing must clear every wall within this time",
       "thesis 5.3 (judged by eye there)", lo=0.0, hi=1e6, lo_open=True, reason=_TIME_REASON, dim=0.5),
    _k("criteria.max_bounce", "float", 0.15, "m", "largest bounce back from the quay at berthing",
       "thesis 6.1 (15 cm)", lo=0.0, hi=1e5, lo_open=True, reason=_DIST_REASON, dim=1, optional=True),
    _k("criteria.max_impact_speed", "float", None, "m/s", "largest impact speed at the quay", "assumed: off (the thesis sets no impact "
       "criterion)", lo=0.0,
       hi=100.0, lo_open=True, reason="assumed: beyond any vessel", dim=0.5, optional=True),
    _k("criteria.no_recontact", "bool", True, "", "no contact after leaving the quay", "thesis 5.3"),
    _k("criteria.recontact_clearance", "float", 0.05, "m", "clearance that counts as having left the quay",
       "assumed: 5 cm at model scale", lo=0.0, hi=1e5, lo_open=True, reason=_DIST_REASON, dim=1),
    _k("criteria.max_final_error", "float", None, "m", "largest distance from the final set-point at t_end",
       "assumed: off (the thesis judges the final pose by eye)", lo=0.0, hi=1e5, lo_open=True, reason=_DIST_REASON, dim=1, optional=True),
    # [ferry]: the autonomous ferry (control.controller = "ferry", docking/ferry.py, docs/ferry.md)
    _k("ferry.round_trips", "int", 3, "", "round trips A -> B -> A in one run", "issue 13: three round trips",
       lo=1, hi=50, reason="assumed: 50 round trips (about 7 h at the default headway) bound one run"),
    _k("ferry.quay_a", "vector", [0.0, 10.0], "m", "quay A: a point [N, E] on both of its walls",
       "ours: a corner on the south shore (walls N = 0 and E = 10)", lo=-1e5, hi=1e5, reason=_POS_REASON,
       dim=1, n=2),
    _k("ferry.beta_a", "angles", [180.0, 90.0], "deg", "into-quay angles of quay A's walls",
       "ours: south shore, side wall east of the route", lo=-360.0, hi=360.0, reason=_ANGLE_REASON),
    _k("ferry.berth_a", "vector", [0.0, 10.0, 90.0], "m, m, deg", "berth set-point at quay A [N, E, heading]",
       "ours: the corner, heading along the main wall (the thesis's berth set-point is its corner, 5.2)",
       lo=-1e5, hi=1e5, reason=_POS_REASON, dim=(1, 1, 0), n=3,
       allowed="N, E in [-1e5, 1e5] m; heading in [-360, 360] deg"),
    _k("ferry.quay_b", "vector", [60.0, -10.0], "m", "quay B: a point [N, E] on both of its walls",
       "ours: a corner on the north shore, 63 m = 32 L_pp from quay A (walls N = 60 and E = -10)",
       lo=-1e5, hi=1e5, reason=_POS_REASON, dim=1, n=2),
    _k("ferry.beta_b", "angles", [0.0, 270.0], "deg", "into-quay angles of quay B's walls",
       "ours: north shore, side wall west of the route", lo=-360.0, hi=360.0, reason=_ANGLE_REASON),
    _k("ferry.berth_b", "vector", [60.0, -10.0, 270.0], "m, m, deg", "berth set-point at quay B [N, E, heading]",
       "ours: quay B's corner, heading west: a different position and orientation from A", lo=-1e5, hi=1e5,
       reason=_POS_REASON, dim=(1, 1, 0), n=3, allowed="N, E in [-1e5, 1e5] m; heading in [-360, 360] deg"),
    _k("ferry.waypoints", "points", [[3.0, 7.0], [20.0, 5.0], [40.0, -5.0], [57.0, -7.0]], "m",
       "route A -> B as [N, E] points (B -> A sails it reversed); the first and last are the departure "
       "and hand-over points", "ours: first and last 3 m off both walls of their quay, like the thesis's "
       "start 3 m and 5 m off its corner (5.2)", lo=-1e5, hi=1e5, reason=_POS_REASON, dim=1),
    _k("ferry.acceptance_radius", "float", 4.0, "m", "circle of acceptance R of the waypoint switch",
       "Fossen 2021 ch. 12: rule of thumb 2 L_pp (cs3: 3.9 m)", lo=0.1, hi=100.0,
       reason="assumed: from a few cm to 50 cs3 lengths", dim=1),
    _k("ferry.lookahead", "float", 4.0, "m", "lookahead distance Delta of the LOS law",
       "Fossen 2021 ch. 12: typically 1.5-2.5 L_pp; ours 2 L_pp", lo=0.1, hi=100.0,
       reason="assumed: as ferry.acceptance_radius", dim=1),
    _k("ferry.handover_radius", "float", 1.0, "m", "path length to go at which transit hands over to "
       "the thesis's approach (DP)", "ours: half a vessel length", lo=0.05, hi=20.0,
       reason="assumed: up to 10 cs3 lengths", dim=1),
    _k("ferry.speed_limit", "float", 0.5, "m/s", "transit speed limit U_max",
       "assumed: a 5 kn harbour speed limit at full scale is 2.6 m/s, 0.47 m/s at 1:30 (Froude)",
       lo=0.01, hi=1.4, reason="cs3's top speed is 10 N / 6.9 N s/m = 1.45 m/s", dim=0.5),
    _k("ferry.approach_speed", "float", 0.1, "m/s", "speed at the hand-over (end of the slow-down), "
       "at most ferry.speed_limit", "ours: 0.55 m/s (1 kn) full scale", lo=0.0, hi=1.4,
       reason="as ferry.speed_limit", dim=0.5),
    _k("ferry.slowdown_distance", "float", 10.0, "m", "path length to go at which the slow-down begins, "
       "more than ferry.handover_radius", "ours: 5 L_pp", lo=0.1, hi=200.0,
       reason="assumed: up to 100 cs3 lengths", dim=1),
    _k("ferry.departure_radius", "float", 1.0, "m", "DEPART ends within this distance of the departure "
       "waypoint", "ours: half a vessel length", lo=0.05, hi=20.0, reason="assumed: up to 10 cs3 lengths",
       dim=1),
    _k("ferry.departure_heading_tolerance", "float", 30.0, "deg", "... and with the bow within this angle "
       "of the first segment", "ours: LOS takes over once the bow points roughly along the route",
       lo=1.0, hi=180.0),
    _k("ferry.min_quay_time", "float", 100.0, "s", "shortest stay at a quay", "thesis Table 5.1 (100 s)",
       lo=0.0, hi=1e5, reason=_TIME_REASON, dim=0.5),
    _k("ferry.first_departure", "float", 100.0, "s", "scheduled time of the first departure (from A)",
       "ours: the first departure after min_quay_time", lo=0.0, hi=1e5, reason=_TIME_REASON, dim=0.5),
    _k("ferry.headway", "float", 520.0, "s", "time between scheduled departures; the run ends at "
       "first_departure + 2 round_trips headway", "ours: the calm-air cycle (about 430 s) plus 20 %",
       lo=1.0, hi=1e5, reason=_TIME_REASON, dim=0.5),
    _k("ferry.delay_tolerance", "float", 1.0, "s", "a departure later than this after its scheduled time "
       "breaks the schedule", "ours", lo=0.0, hi=1e5, reason=_TIME_REASON, dim=0.5),
    _k("ferry.speed_omega", "float", 0.15, "rad/s", "bandwidth of the transit speed loop",
       "ours: half the DP bandwidth (control.dp_omega, docs/thesis-notes.md section 7)", lo=1e-3, hi=10.0,
       reason=_OMEGA_REASON, dim=-0.5),
    _k("ferry.heading_omega", "float", 0.3, "rad/s", "bandwidth of the transit heading loop",
       "ours: the DP bandwidth", lo=1e-3, hi=10.0, reason=_OMEGA_REASON, dim=-0.5),
)

#: ``{dotted name: Key}``.
SCHEMA = {k.name: k for k in KEYS}
#: Table names in declaration order ("" holds the top-level keys).
TABLES = tuple(dict.fromkeys(k.table for k in KEYS))


def defaults():
    """Every key with its default, as a nested dict mirroring the TOML file (a new copy)."""
    import copy
    out = {}
    for k in KEYS:
        node = out
        parts = k.name.split(".")
        for p in parts[:-1]:
            node = node.setdefault(p, {})
        node[parts[-1]] = copy.deepcopy(k.default)
    return out


# ------------------------------------------------------------------------------------------
# messages
# ------------------------------------------------------------------------------------------
def show_value(v, limit=60):
    """``repr(v)`` cut to ``limit`` characters (a 10,000-entry list is not echoed whole)."""
    try:
        s = repr(v)
    except Exception:          # pragma: no cover - a repr that raises
        s = f"<{type(v).__name__}>"
    if len(s) <= limit:
        return s
    extra = f" ({len(v)} entries)" if isinstance(v, (list, tuple, dict, str)) else ""
    return s[:limit] + "..." + extra


def _fmt(v):
    if v == math.inf:
        return "inf"
    if v == -math.inf:
        return "-inf"
    return f"{v:.4g}"


def _fmt_bound(v, upper):
    """``v`` to 4 significant digits, rounded into the range it bounds (an upper bound down, a
    lower one up), so that the value shown is itself accepted."""
    text = _fmt(v)
    if not math.isfinite(v) or v == 0.0 or float(text) == v or (float(text) < v) == upper:
        return text
    step = 10.0 ** (math.floor(math.log10(abs(v))) - 3)
    return _fmt((math.floor if upper else math.ceil)(v / step) * step)


def _range_text(k, lo=None, hi=None, reason=None, unit=None):
    lo = k.lo if lo is None else lo
    hi = k.hi if hi is None else hi
    reason = k.reason if reason is None else reason
    unit = k.unit if unit is None else unit
    u = f" {unit}" if unit else ""
    s = f"{'(' if k.lo_open else '['}{_fmt_bound(lo, False)}, {_fmt_bound(hi, True)}{')' if k.hi_open else ']'}{u}"
    return s + (f" ({reason})" if reason else "")


# ------------------------------------------------------------------------------------------
# per-key checks
# ------------------------------------------------------------------------------------------
def _number(key, field, v, lo=None, hi=None, reason=None, unit=None):
    unit = key.unit if unit is None else unit
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        u = f" ({unit})" if unit else ""
        raise ConfigError(field, f"must be a number{u}, got {show_value(v)}")
    try:
        x = float(v)
    except OverflowError:
        x = math.inf
    if not math.isfinite(x):
        raise ConfigError(field, f"must be finite, got {show_value(v)}")
    lo = key.lo if lo is None else lo
    hi = key.hi if hi is None else hi
    if (x <= lo if key.lo_open else x < lo) or (x >= hi if key.hi_open else x > hi):
        raise ConfigError(field, f"must be in {_range_text(key, lo, hi, reason, unit)}, got {show_value(v)}")
    return x


def check_value(name, v, cfg=None):
    """Validate one key's value; return it normalised (floats, lists of floats, None).

    ``cfg`` (the scenario being resolved, its earlier keys already checked) gives the bounds that
    depend on other keys (``wind.speed`` and ``scale`` on ``vessel.preset``).
    Raises :class:`~docking.errors.ConfigError` naming the key and what is allowed.
    """
    k = SCHEMA[name]
    if k.optional and (v is None or (isinstance(v, str) and v.lower() in NONE_WORDS)):
        return None
    kind = k.kind
    if kind == "float":
        lo, hi, reason = _dynamic_bounds(name, cfg)
        return _number(k, name, v, lo, hi, reason)
    if kind == "int":
        if isinstance(v, bool) or not isinstance(v, int) or not k.lo <= v <= k.hi:
            if k.hi < 2 ** 63 - 1:
                raise ConfigError(name, f"must be an integer in [{k.lo:g}, {k.hi:g}]"
                                        f"{' (' + k.reason + ')' if k.reason else ''}, got {show_value(v)}")
            raise ConfigError(name, f"must be a non-negative integer (at most 2**63 - 1), got {show_value(v)}")
        return v
    if kind == "points":
        if not isinstance(v, (list, tuple)) or len(v) < 2:
            raise ConfigError(name, f"must be a list of at least 2 [N, E] points ({k.unit}), got {show_value(v)}")
        out = []
        for i, p in enumerate(v):
            if not isinstance(p, (list, tuple)) or len(p) != 2:
                raise ConfigError(f"{name}[{i}]", f"must be [N, E] ({k.unit}), got {show_value(p)}")
            out.append([_number(k, f"{name}[{i}][{c}]", x) for c, x in enumerate(p)])
        return out
    if kind == "bool":
        if not isinstance(v, bool):
            raise ConfigError(name, f"must be true or false, got {show_value(v)}")
        return v
    if kind == "str":
        if not isinstance(v, str):
            raise ConfigError(name, f"must be a string, got {show_value(v)}")
        if any(c in v for c in "\n\r\0"):
            raise ConfigError(name, f"must be one line of text, got {show_value(v)}")
        if name == "name" and not v.strip():
            raise ConfigError(name, "must not be empty (it heads every line the run prints)")
        return v
    if kind == "choice":
        reg = getattr(k.choices, "registry", None)
        if reg is not None:
            from . import registry
            if isinstance(v, str) and registry.is_reference(v):
                return v
        choices = k.allowed_choices()
        if not isinstance(v, str) or v not in choices:
            raise ConfigError(name, f"must be one of {', '.join(map(str, choices))}, got {show_value(v)}")
        return v
    if kind == "controller":
        return _controller(name, v)
    if kind == "vector":
        if not isinstance(v, (list, tuple)) or len(v) != k.n:
            raise ConfigError(name, f"must be a list of {k.n} numbers ({k.unit}), got {show_value(v)}")
        units = k.unit.split(", ")
        units = units if len(units) == k.n else [k.unit] * k.n
        out = []
        for i, x in enumerate(v):
            lo, hi, reason = None, None, None
            if units[i] == "deg":
                lo, hi, reason = -360.0, 360.0, _ANGLE_REASON
            elif k.reason.startswith(_POS_REASON):
                reason = _POS_REASON
            out.append(_number(k, f"{name}[{i}]", x, lo, hi, reason, units[i]))
        return out
    if kind == "angles":
        if not isinstance(v, (list, tuple)) or not 1 <= len(v) <= 8:
            raise ConfigError(name, f"must be a list of 1 to 8 wall angles in degrees, got {show_value(v)}")
        return [_number(k, f"{name}[{i}]", x) for i, x in enumerate(v)]
    if kind == "floats":
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            v = [v]
        if not isinstance(v, (list, tuple)) or not 1 <= len(v) <= k.n:
            raise ConfigError(name, f"must be a number or a list of 1 to {k.n} numbers ({k.unit}), got {show_value(v)}")
        return [_number(k, f"{name}[{i}]", x) for i, x in enumerate(v)]
    if kind == "float_or_3":
        if isinstance(v, (list, tuple)):
            if len(v) != 3:
                raise ConfigError(name, f"must be a number or a list of 3 numbers ({k.unit}), got {show_value(v)}")
            return [_number(k, f"{name}[{i}]", x) for i, x in enumerate(v)]
        return _number(k, name, v)
    raise AssertionError(f"schema: unknown kind {kind!r} of {name}")      # pragma: no cover


def _dynamic_bounds(name, cfg):
    """``(lo, hi, reason)`` of a key whose range depends on other keys, else ``(None, None, None)``."""
    if cfg is None or name not in ("wind.speed", "current.speed", "scale", "sim.t_end"):
        return None, None, None
    if name == "sim.t_end":
        if cfg.get("sim", {}).get("allow_long") is True:
            return None, None, None
        return None, T_END_CAP, (f"bounds the run's time and memory; set sim.allow_long = true for up to "
                                 f"{T_END_CAP_LONG:g} s")
    preset = cfg.get("vessel", {}).get("preset")
    try:
        _, _, model_scale = _vessel_facts(preset)
    except Exception:          # an unknown preset is reported by its own check
        return None, None, None
    if name == "wind.speed":
        return 0.0, 60.0 / math.sqrt(model_scale), (f"60 m/s full scale (beyond any storm) for the "
                                                    f"1:{model_scale:g} {preset}")
    if name == "current.speed":
        return 0.0, MAX_CURRENT_FULL_SCALE / math.sqrt(model_scale), (
            f"{MAX_CURRENT_FULL_SCALE:g} m/s full scale (beyond any tidal current at a quay) for the "
            f"1:{model_scale:g} {preset}")
    return model_scale / 1000.0, model_scale, (f"for vessel.preset {preset}, a 1:{model_scale:g} model: "
                                               f"{_fmt(model_scale)} is full size, {_fmt(model_scale / 1000)} "
                                               f"is 1:1000, the smallest the wind model covers")


_REF = re.compile(r"^[A-Za-z_]\w*(\.[A-Za-z_]\w*)*:[A-Za-z_]\w*(\.[A-Za-z_]\w*)*$")


def _controller(name, v):
    from . import registry
    if callable(v):                      # a factory passed from Python (docking.run)
        return v
    names = registry.CONTROLLERS.names()
    if isinstance(v, str) and (v in names or _REF.match(v)):
        return v
    raise ConfigError(name, f"must be a registered controller ({', '.join(names)}) or a "
                            f"\"package.module:attribute\" reference, got {show_value(v)}")


# ------------------------------------------------------------------------------------------
# cross-field checks
# ------------------------------------------------------------------------------------------
def _vessel_facts(preset):
    """``(L_oa m, mass kg, model scale)`` of a vessel preset as written (scale 1), from its
    :class:`docking.presets.VesselPreset` (:data:`docking.registry.VESSELS`)."""
    from .presets import get_vessel
    entry = get_vessel(preset)                   # ConfigError naming vessel.preset if unknown
    params = entry.vessel()
    return float(params.L_oa), float(params.mass), float(entry.scale)


def _free_directions(betas):
    """True if some direction from the quay point leads away from every wall (water is left)."""
    a = sorted(b % 360.0 for b in betas)
    gaps = [b - a_ for a_, b in zip(a, a[1:])] + [a[0] + 360.0 - a[-1]]
    return max(gaps) > 180.0 + 1e-9


def check_config(cfg):
    """Cross-field checks of a resolved (validated, unscaled) config; raise ConfigError naming the key.

    Every check that fails is an error with what to set (a combination that would run but could not
    be what was meant, such as a 68 m vessel in a 3 x 5 m model-scale quay, is refused too).
    """
    u = cfg["unberthing"]
    if u["adaptive_reset"] and u["method"] != "UNB1":
        raise ConfigError("unberthing.adaptive_reset", "applies to method UNB1 only")
    f = cfg["ferry"]
    if f["approach_speed"] > f["speed_limit"]:
        raise ConfigError("ferry.approach_speed", f"must be <= ferry.speed_limit = {f['speed_limit']:g} m/s, "
                                                  f"got {show_value(f['approach_speed'])}")
    if f["slowdown_distance"] <= f["handover_radius"]:
        raise ConfigError("ferry.slowdown_distance", f"must exceed ferry.handover_radius = "
                                                     f"{f['handover_radius']:g} m, got {show_value(f['slowdown_distance'])}")
    for side in ("a", "b"):                  # each quay's walls must leave water, as quay.beta's
        if not _free_directions(f[f"beta_{side}"]):
            raise ConfigError(f"ferry.beta_{side}", f"the walls through ferry.quay_{side} enclose no water (every "
                                                    f"direction leads into a wall); wall angles must lie within "
                                                    f"less than 180 deg of one another, got {show_value(f[f'beta_{side}'])}")

    preset = cfg["vessel"]["preset"]
    L, mass, model_scale = _vessel_facts(preset)
    lam = cfg["scale"]
    # scale: the vessel must stay between full size and the wind model's 1:1000
    lo_s, hi_s = model_scale / 1000.0, model_scale
    if not lo_s <= lam <= hi_s:
        raise ConfigError("scale", f"must be in [{_fmt(lo_s)}, {_fmt(hi_s)}] for vessel.preset {preset} (a 1:"
                                   f"{model_scale:g} model: scale {_fmt(hi_s)} is full size, {_fmt(lo_s)} is "
                                   f"1:1000, the smallest the wind model covers), got {show_value(lam)}")
    # wind speed: 60 m/s full scale (docking/wind.py WindParams), as written
    vmax = 60.0 / math.sqrt(model_scale)
    ws = cfg["wind"]["speed"]
    if ws > vmax:
        raise ConfigError("wind.speed", f"must be in [0, {_fmt_bound(vmax, True)}] m/s for vessel.preset {preset} (60 m/s "
                                        f"full scale at 1:{model_scale:g}, beyond any storm), got {show_value(ws)}")

    # current: 5 m/s full scale, as written
    cmax = MAX_CURRENT_FULL_SCALE / math.sqrt(model_scale)
    cs = cfg["current"]["speed"]
    if cs > cmax:
        raise ConfigError("current.speed", f"must be in [0, {_fmt_bound(cmax, True)}] m/s for vessel.preset {preset} "
                                           f"({MAX_CURRENT_FULL_SCALE:g} m/s full scale at 1:{model_scale:g}, beyond "
                                           f"any tidal current at a quay), got {show_value(cs)}")

    # run length, step count, gust grid
    sim = cfg["sim"]
    t_end = sim["t_end"]
    if t_end > T_END_CAP and not sim["allow_long"]:
        raise ConfigError("sim.t_end", f"must be <= {T_END_CAP:g} s (bounds the run's time and memory; set "
                                       f"sim.allow_long = true for up to {T_END_CAP_LONG:g} s), got {show_value(t_end)}")
    if t_end / sim["max_step"] > MAX_STEPS:
        raise ConfigError("sim.max_step", f"must be >= sim.t_end/{MAX_STEPS:,} = {t_end / MAX_STEPS:.3g} s "
                                          f"(bounds the run's steps), got {show_value(sim['max_step'])}")
    w = cfg["wind"]
    if w["spectrum"] != "none":
        sq = math.sqrt(model_scale)             # full-scale seconds per written second (scale-invariant)
        t_full = max(t_end * 1.05, 10.0 / math.sqrt(lam)) * sq
        dt = 0.2 / w["f_max"]
        n_grid = math.ceil(t_full / dt)
        if n_grid > MAX_GUST_GRID:
            t_max = MAX_GUST_GRID * dt / sq / 1.05
            raise ConfigError("sim.t_end", f"with wind.spectrum = {w['spectrum']} and wind.f_max = {w['f_max']:g} "
                                           f"Hz the gust record needs {n_grid:,} samples (limit {MAX_GUST_GRID:,}); "
                                           f"set sim.t_end <= {t_max:.4g} s or lower wind.f_max, got {t_end:g}")
        if w["f_max"] * t_full < 1.0 + 1e-9:
            raise ConfigError("wind.f_max", f"must be >= {1.0 / t_full:.3g} Hz with wind.spectrum = "
                                            f"{w['spectrum']} (one gust period must fit in the run, "
                                            f"{t_full:.4g} s full scale), got {show_value(w['f_max'])}")

    # quay geometry
    q = cfg["quay"]
    betas = q["beta"]
    if q.get("length") is not None and len(q["length"]) not in (1, len(betas)):
        raise ConfigError("quay.length", f"must be one length or one per wall ({len(betas)} walls in quay.beta), "
                                         f"got {show_value(q['length'])}")
    turns = [round(b % 360.0, 9) % 360.0 for b in betas]
    for i, t in enumerate(turns):
        if t in turns[:i]:
            raise ConfigError("quay.beta", f"walls {turns.index(t)} and {i} are one wall (the same angle "
                                           f"through quay.position, mod 360 deg): give each wall once, "
                                           f"got {show_value(betas)}")
    if not _free_directions(betas):
        raise ConfigError("quay.beta", f"the walls through quay.position enclose no water (every direction "
                                       f"leads into a wall); wall angles must lie within less than 180 deg of "
                                       f"one another, got {show_value(betas)}")
    s = cfg["start"]["pose"]
    for i, b in enumerate(betas):
        rb = math.radians(b)
        p = (s[0] - q["position"][0]) * math.cos(rb) + (s[1] - q["position"][1]) * math.sin(rb)
        if p > 0:
            raise ConfigError("start.pose", f"{show_value(s)} is {p:.4g} m past the wall quay.beta[{i}] = {b:g} "
                                            f"deg through quay.position {show_value(q['position'])}; the vessel "
                                            f"must start on the open side of every wall")
    # vessel size against the geometry the scenario is written for
    pts = [tuple(q["position"]), tuple(s[:2]), tuple(cfg["mission"]["berth"][:2]),
           tuple(cfg["mission"]["final"][:2])]
    span = max(math.dist(a, b) for a in pts for b in pts)
    if L is not None and span > 0 and L > 4.0 * span:
        k = L / 2.275
        raise ConfigError("vessel.preset", f"{preset} is {L:.4g} m long but the scenario's geometry "
                                           f"(quay.position, start.pose, mission.berth, mission.final) spans "
                                           f"{span:.3g} m, written for a model-scale vessel; write them at the "
                                           f"{preset}'s size (about x{k:.3g}: quay.position = "
                                           f"[{q['position'][0] * k:.4g}, {q['position'][1] * k:.4g}]) or pick a "
                                           f"model-scale preset (cs3)")
    # fender stiffness/damping against the vessel mass (Froude-invariant as written)
    if mass is not None and q["stiffness"] is not None and q["stiffness"] > 1e4 * mass:
        raise ConfigError("quay.stiffness", f"must be <= {1e4 * mass:.4g} N/m for the {preset} ({mass:.4g} kg): "
                                            f"a contact oscillation sqrt(k/m) above 100 rad/s needs solver steps "
                                            f"below 10 ms all along the quay stay (no fender is that stiff), got "
                                            f"{show_value(q['stiffness'])}")
    if mass is not None and q["damping"] is not None and q["damping"] > 1e3 * mass:
        raise ConfigError("quay.damping", f"must be <= {1e3 * mass:.4g} N s/m for the {preset} ({mass:.4g} kg): "
                                          f"a contact decay rate c/m above 1000 1/s makes the flow stiff, got "
                                          f"{show_value(q['damping'])}")


# ------------------------------------------------------------------------------------------
# documentation
# ------------------------------------------------------------------------------------------
def _default_text(k):
    d = k.default
    if d is None:
        return "none"
    if isinstance(d, bool):
        return "true" if d else "false"
    if isinstance(d, str):
        return f'"{d}"'
    if isinstance(d, list):
        return "[" + ", ".join(_default_text(type("_", (), {"default": x})) if isinstance(x, list)
                               else f"{x:g}" for x in d) + "]"
    return f"{d:g}"


def _allowed_text(k):
    if k.allowed:
        return k.allowed
    if k.kind in ("choice",):
        return " \\| ".join(k.allowed_choices())
    if k.kind == "controller":
        return "a registered controller (" + ", ".join(_controller_names()) + ") or `pkg.module:attr`"
    if k.kind == "bool":
        return "true \\| false"
    if k.kind == "str":
        return "text"
    if k.kind == "int":
        return f"integer in [{k.lo:g}, {k.hi:g}]" if k.hi < 2 ** 63 - 1 else "integer >= 0"
    shape = {"vector": f"{k.n} numbers, each ", "angles": "1 to 8 numbers, each ", "points": "[N, E] pairs, each ",
             "floats": f"1 to {k.n} numbers, each ",
             "float_or_3": "a number or 3, each "}.get(k.kind, "")
    s = shape + _range_text(k, reason="").replace(f" {k.unit}", "") if k.unit else shape + _range_text(k, reason="")
    if k.optional:
        s += " or none"
    return s


def _controller_names():
    try:
        from . import registry
        return registry.CONTROLLERS.names()
    except Exception:          # pragma: no cover
        return ("thesis",)


def _dim_text(k):
    if k.dim is None or k.dim == 0:
        return "-"
    if isinstance(k.dim, tuple):
        return ", ".join(f"{d:g}" for d in k.dim)
    return f"{k.dim:g}"


def describe(table=None):
    """Plain-text table of the keys (of one ``table``, or all), as ``docking keys`` prints it."""
    rows = [k for k in KEYS if table is None or k.table == table]
    if not rows:
        raise ConfigError("TABLE", f"must be one of {', '.join(t or '(top level)' for t in TABLES)}, "
                                   f"got {show_value(table)}")
    lines = []
    for k in rows:
        lines.append(f"{k.name}  ({_allowed_text(k).replace(chr(92), '')}{', ' + k.unit if k.unit else ''}; "
                     f"default {_default_text(k)})")
        lines.append(f"    {k.doc}")
        if k.reason:
            lines.append(f"    range: {k.reason}")
        lines.append(f"    source: {k.source}; Froude dimension: {_dim_text(k)}")
    return "\n".join(lines)


def markdown():
    """The text of ``docs/scenario-keys.md`` (generated; ``tests/docking/test_schema.py`` checks it)."""
    out = ["# Scenario keys", "",
           "Generated from `docking/schema.py` by `python -m docking keys --markdown > docs/scenario-keys.md`;",
           "do not edit by hand (a test fails when this file is stale). `docking keys [TABLE]` prints the",
           "same in the terminal, and `docking show NAME` prints a resolved scenario.", "",
           "A scenario file is TOML; every key has a default, so a file states only what differs. Units are",
           "SI with angles in degrees. *Froude* is the exponent of the scale factor lambda applied by",
           "`scale` (length 1, time and speed 1/2, force 3, moment 4, rad/s -1/2). Optional keys take the",
           "word `none`.", "",
           "Checks across keys (each refused with exit 2 and a message saying what to set):", "",
           f"* `scale` must keep the vessel between full size and 1:1000 (for the 1:30 `cs3`: [0.03, 30]).",
           "* `wind.speed` at most 60 m/s full scale, i.e. 60/sqrt(model scale) as written (10.95 m/s for `cs3`).",
           f"* `sim.t_end` at most {T_END_CAP:g} s unless `sim.allow_long = true` (then {T_END_CAP_LONG:g} s); "
           f"`sim.max_step` at least `sim.t_end`/{MAX_STEPS:,}.",
           f"* with gusts, the gust record at most {MAX_GUST_GRID:,} samples, and `wind.f_max` at least one "
           "period per run.",
           "* `quay.beta`: the walls must leave water (angles within less than 180 deg of one another); "
           "`start.pose` on the open side of every wall.",
           "* `vessel.preset` must fit the geometry: a vessel longer than 4x the span of quay.position, "
           "start.pose, mission.berth and mission.final is refused (a 68 m `psv` in the 3 x 5 m model quay).",
           "* `quay.length`: one length or one per wall of `quay.beta`; `quay.fenders` must lie on the walls "
           "(checked when the quay is built).",
           "* `quay.stiffness` <= 1e4 x vessel mass (sqrt(k/m) <= 100 rad/s), `quay.damping` <= 1e3 x mass.",
           "* `unberthing.adaptive_reset` only with `unberthing.method = UNB1`.",
           "* `ferry.approach_speed` <= `ferry.speed_limit`; `ferry.slowdown_distance` > `ferry.handover_radius`; "
           "with `control.controller = \"ferry\"`, `sim.t_end` must cover the timetable (docs/ferry.md).", ""]
    for t in TABLES:
        out += [f"## {'[' + t + ']' if t else 'top level'}", "",
                "| key | type / allowed | unit | default | Froude | meaning | source |",
                "|---|---|---|---|---|---|---|"]
        for k in KEYS:
            if k.table != t:
                continue
            meaning = k.doc.rstrip(".") + "." + (f" Range: {k.reason}." if k.reason else "")
            out.append(f"| `{k.name}` | {_allowed_text(k)} | {k.unit or '-'} | {_default_text(k)} | "
                       f"{_dim_text(k)} | {meaning} | {k.source} |")
        out.append("")
    return "\n".join(out)
