"""An autonomous ferry: the thesis's docking controller inside a round-trip shuttle.

The thesis ends (Steinsvik 2019, ch. 6) by asking for its controller inside a fully autonomous
vessel, with transit and with the system reset for a new round of docking. This module is that
vessel's controller, the platform's registered controller ``"ferry"`` (:data:`FERRY`, a
:class:`docking.platform.Controller`; a scenario picks it with ``control.controller = "ferry"``,
``docking run ferry_shuttle`` runs it): a factory ``ferry_controller(config, plant) ->
(hybrid.composite.HybridSubsystem, x0)`` whose inputs are the plant signals
(:data:`docking.layout.PLANT_OUTPUT`) and whose output is the commanded generalised force
``(X_c, Y_c, N_c)`` (body frame, N, N, N m); its mode names are :data:`MODE_NAMES`. Its hooks:
the plant on both quays' walls (:func:`make_ferry_plant`, by :func:`docking.make_plant`), the
per-docking/per-leg judge (:func:`evaluate`) and the figures (:mod:`docking.ferry_plots`).
The ``[ferry]`` keys are declared in :mod:`docking.schema` (:data:`FERRY_KEYS`).

Blocks (each a :class:`~hybrid.composite.HybridSubsystem`, wired by :func:`~hybrid.composite.connect`)
---------------------------------------------------------------------------------------------------
``ferry``      the supervisor (:class:`FerrySupervisor`): mode, docking counter, leg, the
               thesis's reference model (2.19), PID integrator (4.1) and memories (frozen
               force, wind at arrival). State output only (no feed-through).
``guidance``   lookahead LOS guidance, :class:`docking.guidance.LOSGuidance` (waypoint jumps).
``transit``    speed profile with slow-down and heading control, :class:`docking.transit.TransitController`.
``cmd``        memoryless: the force of the active mode, from the thesis's control laws
               (:mod:`docking.controllers`: DP (2.14)-(2.18), berthing (4.3)-(4.6), UNB2 (4.8)-(4.10))
               or the transit block's force.

Mode order (the whole trip)
---------------------------
Within docking ``k`` (k = 0, 1, ..., 2 n_trips; quay A for even k, quay B for odd k) the mode
``m`` runs through

=====  ============  =====================================================================
  m     name          law and the jump that ends it (signed guard, ``<= 0`` switches)
=====  ============  =====================================================================
  1     APPROACH      DP on the reference model towards the berth (thesis sup 1); ends
                      within ``mission.berth_switch_distance`` of every wall of the
                      *active* quay (4.2, 4.4)
  2     QUAY          berthing/quayside force (thesis sup 2); ends at the scheduled
                      departure ``first_departure + k headway`` but not before
                      ``min_quay_time`` at the quay (never in the last docking)
  3     UNBERTH       UNB1: DP on the reset reference; UNB2: reversed force (thesis sup 3);
                      ends when the active quay's walls are cleared by
                      ``unberthing.switch_distance`` (UNB1: all walls, SW2; UNB2: the
                      scenario's SW1/SW2)
  4     DEPART        DP to the departure pose (first waypoint of the leg, heading along
                      the first segment; thesis sup 4 / the final set-point); ends within
                      ``departure_radius`` and ``departure_heading_tolerance`` of it
  5     TRANSIT       LOS guidance + transit speed/heading control; ends when the path
                      length to go (along the path) is below ``handover_radius``: the
                      vessel is abreast of the leg's last waypoint or within that distance
                      before it, whatever its cross-track error
=====  ============  =====================================================================

and the jump that ends TRANSIT starts docking ``k + 1`` in APPROACH: the docking counter is
raised by one and the per-docking state is reset (reference model to the current pose and
velocity, bumpless; integrator and memories to zero; set-point to the next quay's berth).
Docking 0 begins in QUAY at quay A (the ferry starts moored); the last docking ``2 n_trips``
ends in QUAY. So the trip is ``(0,2) (0,3) (0,4) (0,5) (1,1) ... (1,5) (2,1) ... (2n,1) (2n,2)``:
the phase ``5 k + m`` rises by exactly one at every supervisor jump (monotone within a docking,
reset between dockings). :func:`check_mode_order` checks a run against it.

Quays. Today's walls are infinite lines (:mod:`docking.quay`), so the route is laid as a
crossing between two parallel shores: quay A's corner on the south shore, quay B's on the north,
their side walls (the second wall of each corner) lie east of the route at A and west of it at B.
The plant carries every wall (contact with any of them counts), but the supervisor's arrival
and clearance guards and the berthing bias use only the walls of the quay of the current docking.
With finite quays (issue 10) the walls become segments, the shores need not be parallel and the
route may pass behind a quay; the guards then read the active quay's segments.

Run length: until the timetable's end (:func:`timetable_end`), which ``sim.t_end`` must cover.
Froude scaling: the ferry keys are at the scenario's scale as written (model scale for cs3);
``scale != 1`` is refused (:meth:`FerryPlan.from_config`).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import numpy as np

from hybrid.composite import CompositeSystem, HybridSubsystem
from hybrid.sets import Sublevel

from .kinematics import wrap_angle as _wrap
from . import platform as _platform
from . import schema as _schema
from .controllers import (BerthingParams, thesis_bias, arrival_guard, berthing_force, berthing_force_ned, dp_gains,
                          dp_terms, handover_guard, prepare_walls, reset_target, sw2_guard, to_ned,
                          unberthing_force, wind_feedforward_ned, wind_load_estimate, WindFeedforwardParams)
from .errors import ConfigError
from .guidance import LOSGuidance, Route
from .api import _jsonable
from .layout import PLANT_OUTPUT
from .quay import Wall, _check_distinct
from .reference import ReferenceParams, reference_rhs, settled_state
from .transit import TransitController, TransitParams

__all__ = ["FERRY_KEYS", "keys_markdown", "timetable_end", "MODES", "MODE_NAMES", "FERRY_STATE", "FerryPlan",
           "FerrySupervisor", "ferry_subsystems", "ferry_controller", "make_ferry_plant", "FERRY", "run_ferry",
           "FerryReport", "ferry_signals", "docking_metrics", "leg_metrics", "judge", "check_mode_order"]

#: Mode names, by mode number (1..5).
MODES = {1: "APPROACH", 2: "QUAY", 3: "UNBERTH", 4: "DEPART", 5: "TRANSIT"}
#: The same as the platform's mode names (mode ``m`` is ``MODE_NAMES[m - 1]``).
MODE_NAMES = tuple(MODES[m] for m in sorted(MODES))
N_MODES = 5

# ------------------------------------------------------------------------------------------
# the [ferry] scenario table: declared once, in docking/schema.py
# ------------------------------------------------------------------------------------------
#: The ``[ferry]`` keys (:class:`docking.schema.Key`: type, unit, range, Froude dimension, default,
#: source), as the typed scenario schema declares them.
FERRY_KEYS = tuple(k for k in _schema.KEYS if k.table == "ferry")


def keys_markdown():
    """The ``[ferry]`` key table as Markdown (docs/ferry.md carries it; a test keeps them equal)."""
    import json
    rows = ["| key | type | unit | default | range | source |", "|---|---|---|---|---|---|"]
    for k in FERRY_KEYS:
        d = f"{k.default:g}" if isinstance(k.default, float) else json.dumps(k.default)
        r = "-" if not math.isfinite(k.hi) else f"[{k.lo:g}, {k.hi:g}]"
        rows.append(f"| `{k.name}` | {k.kind} | {k.unit or '-'} | `{d}` | {r} | {k.source} |")
    return "\n".join(rows) + "\n"


def timetable_end(config):
    """End of the ferry's timetable, s: ``first_departure + 2 round_trips headway`` (the run's end)."""
    f = config["ferry"]
    return f["first_departure"] + 2 * f["round_trips"] * f["headway"]


# ------------------------------------------------------------------------------------------
# plan: the numbers the blocks use
# ------------------------------------------------------------------------------------------
@dataclass
class FerryPlan:
    """The resolved ferry set-up: quays (walls per quay), berths, route, schedule, laws.

    Built by :meth:`from_config` from a resolved scenario with a ``ferry`` table.
    """

    config: dict
    ferry: dict
    walls: tuple            # (walls of A, walls of B): tuples of docking.quay.Wall
    prepared: tuple         # the same, prepared for docking.controllers
    berths: tuple           # ((N, E, psi rad) of A, of B)
    route: Route
    n_dockings: int         # 2 n_trips + 1 (docking 0 is the departure from A)
    t_end: float
    gains: object = None
    reference: object = None
    berthing: object = None     # (BerthingParams of quay A, of quay B): the bias per wall of each
    transit: TransitParams = None
    vessel: object = None
    extra: dict = field(default_factory=dict)

    @classmethod
    def from_config(cls, config, vessel=None):
        """The plan of a resolved scenario (``config["ferry"]``); ``vessel``: the plant's
        :class:`docking.vessel.VesselParams` (default: the scenario's preset)."""
        if config.get("scale", 1.0) != 1.0:
            raise ConfigError("scale", "the ferry scenario is written at the vessel's own scale; "
                              "scale must be 1 (a Froude-scaled ferry is not tested yet)")
        if config["quay"]["model"] == "hull":
            raise ConfigError("quay.model", "the ferry's controller and metrics measure from the vessel's "
                                            "reference point, so the hull model is not supported for the "
                                            "ferry (a hull starts half a beam into quay A); use step, rigid "
                                            "or fender")
        f = config["ferry"]
        deg = math.radians
        walls = tuple(tuple(Wall(point=tuple(f[f"quay_{q}"]), beta=deg(b)) for b in f[f"beta_{q}"])
                      for q in ("a", "b"))
        for field, ws in (("ferry.beta_a", walls[0]), ("ferry.beta_b", walls[1]),
                          ("ferry.quay_b", walls[0] + walls[1])):      # the plant takes both quays' walls
            try:
                _check_distinct(ws)
            except ConfigError as exc:
                raise ConfigError(field, exc.problem + ("" if field != "ferry.quay_b" else
                                                        " (a wall of quay B is one of quay A's)")) from None
        berths = tuple((f[f"berth_{q}"][0], f[f"berth_{q}"][1], deg(f[f"berth_{q}"][2])) for q in ("a", "b"))
        route = Route(f["waypoints"])
        n_trips = f["round_trips"]
        t_end = timetable_end(config)
        if vessel is None:
            from . import registry
            vessel = registry.VESSELS.get(config["vessel"]["preset"]).vessel()
        c = config["control"]
        gains = dp_gains(vessel.M, vessel.D, omega_n=c["dp_omega"], zeta=c["dp_zeta"])
        ref = ReferenceParams(omega_n=c["ref_omega"], zeta=c["ref_zeta"])
        b = config["berthing"]
        if b["bias_clock"] != "switch":
            raise ConfigError("berthing.bias_clock", 'the ferry starts the bias ramp (4.4) at the berthing switch '
                                                     'only: set berthing.bias_clock = "switch"')
        if b["bias"] is not None:
            berthing = (BerthingParams(b_max=b["bias"], ramp_time=b["ramp_time"]),) * 2
        else:       # the thesis's 10 % of the thrust capacity towards each wall of each quay (4.2.2)
            from .presets import get_vessel
            tau_max = get_vessel(config["vessel"]["preset"]).thruster_params().tau_max
            berthing = tuple(BerthingParams(b_max=thesis_bias(tau_max, prepare_walls(w), berths[q][2]),
                                            ramp_time=b["ramp_time"]) for q, w in enumerate(walls))
        tp = TransitParams(speed_limit=f["speed_limit"], approach_speed=f["approach_speed"],
                           slowdown_distance=f["slowdown_distance"], handover_distance=f["handover_radius"],
                           speed_omega=f["speed_omega"], heading_omega=f["heading_omega"])
        plan = cls(config, f, walls, tuple(prepare_walls(w) for w in walls), berths, route, 2 * n_trips + 1,
                   t_end, gains, ref, berthing, tp, vessel)
        plan._check_geometry()
        return plan

    def _check_geometry(self):
        for q, name in ((0, "a"), (1, "b")):
            b = self.berths[q]
            for i, w in enumerate(self.walls[q]):
                if w.penetration((b[0], b[1], 0.0)) > 1e-9:
                    raise ConfigError(f"ferry.berth_{name}", f"lies past wall {i} of quay {name.upper()}")
        for qi, ws in enumerate(self.walls):
            for i, w in enumerate(ws):
                for k, p in enumerate(self.route.forward):
                    if w.penetration((p[0], p[1], 0.0)) > -0.5:
                        raise ConfigError(f"ferry.waypoints[{k}]", f"is within 0.5 m of (or past) wall {i} of "
                                          f"quay {'AB'[qi]}; today's walls are infinite lines, lay the route "
                                          "clear of every wall line")

    def quay_of(self, k):
        """Quay index of docking ``k``: 0 (A) for even k, 1 (B) for odd k."""
        return int(k) % 2

    def departure_pose(self, leg):
        pts = self.route.points(leg)
        return (pts[0][0], pts[0][1], math.atan2(pts[1][1] - pts[0][1], pts[1][0] - pts[0][0]))

    def scheduled_departure(self, k):
        f = self.ferry
        return f["first_departure"] + k * f["headway"]


# ------------------------------------------------------------------------------------------
# the supervisor
# ------------------------------------------------------------------------------------------
FERRY_STATE = ("Nd", "Ed", "psid", "Nd_dot", "Ed_dot", "psid_dot", "Nd_ddot", "Ed_ddot", "psid_ddot",
               "zN", "zE", "zpsi", "mode", "t_mode", "fN", "fE", "fpsi", "wbN", "wbE", "wbpsi",
               "rN", "rE", "rpsi", "k", "leg")
FERRY_OUTPUT = FERRY_STATE + ("in_transit",)
FERRY_INPUT = PLANT_OUTPUT.names + ("to_go",)
I = {n: i for i, n in enumerate(FERRY_STATE)}
_M, _TM, _F, _WB, _R, _K, _LEG = I["mode"], I["t_mode"], I["fN"], I["wbN"], I["rN"], I["k"], I["leg"]
_ZERO3 = (0.0, 0.0, 0.0)
# the supervisor's input, FERRY_INPUT: the plant signals by name (docking.layout.PLANT_OUTPUT), then to_go
_IN_POSE = PLANT_OUTPUT.slice("N", "psi")
_IN_VEL = PLANT_OUTPUT.slice("u_b", "r_b")
_IN_N, _IN_E, _IN_PSI = PLANT_OUTPUT.index("N"), PLANT_OUTPUT.index("E"), PLANT_OUTPUT.index("psi")
_IN_U, _IN_V, _IN_R = PLANT_OUTPUT.index("u_b"), PLANT_OUTPUT.index("v_b"), PLANT_OUTPUT.index("r_b")
_IN_T = PLANT_OUTPUT.index("t")
_IN_WIND = PLANT_OUTPUT.slice("Xw", "Nw")
_IN_TO_GO = FERRY_INPUT.index("to_go")


class FerrySupervisor:
    """Mode, docking counter and leg of the ferry, with the thesis's reference model and integrator.

    See the module docstring for the modes and jumps. Input :data:`FERRY_INPUT` (the plant
    signals and the guidance's path length to go), output :data:`FERRY_OUTPUT` (its state and
    an ``in_transit`` flag), no feed-through.
    """

    state_names = FERRY_STATE
    input_names = FERRY_INPUT
    output_names = FERRY_OUTPUT

    def __init__(self, plan):
        self.plan = plan
        cfg = plan.config
        u = cfg["unberthing"]
        self.unb2 = u["method"] == "UNB2"
        self.reset_distance = u["reset_distance"]
        self.switch = u["switch"] if self.unb2 else "SW2"
        self.d_switch = u["switch_distance"]
        self.d_berth = cfg["mission"]["berth_switch_distance"]
        self.ff = WindFeedforwardParams(enabled=u["wind_feedforward"], accuracy=u["feedforward_accuracy"],
                                        bias=tuple(u["feedforward_bias"]))
        f = plan.ferry
        self.min_quay = f["min_quay_time"]
        self.R_dep = f["departure_radius"]
        self.psi_tol = math.radians(f["departure_heading_tolerance"])
        self.R_hand = f["handover_radius"]
        self.last = plan.n_dockings - 1

    def initial_state(self, pose, wind_body=_ZERO3):
        """Docking 0, moored at quay A: QUAY with the full bias and a frozen force that holds the wind."""
        x = [0.0] * len(FERRY_STATE)
        x[0:9] = settled_state(pose)
        x[_M] = 2.0
        x[_TM] = self.plan.berthing[0].ramp_time
        w = to_ned(wind_body, pose[2])
        x[_F:_F + 3] = (-w[0], -w[1], 0.0)
        x[_WB:_WB + 3] = wind_load_estimate(wind_body, pose[2], self.ff)
        x[_R:_R + 3] = self.plan.berths[0]
        x[_K] = 0.0
        x[_LEG] = -1.0
        return x

    def dp_active(self, m):
        return m == 1 or m == 4 or (m == 3 and not self.unb2)

    def flow(self, x, u):
        d = list(reference_rhs(self.plan.reference, x[_R:_R + 3], x))
        m = int(round(x[_M]))
        if self.dp_active(m):
            d += (u[_IN_N] - x[0], u[_IN_E] - x[1], _wrap(u[_IN_PSI] - x[2]))
        else:
            d += _ZERO3
        d += (0.0, 1.0) + (0.0,) * 11
        return d

    def output(self, x):
        return list(x) + [1.0 if int(round(x[_M])) == 5 else 0.0]

    def guard(self, x, u):
        """The current mode's transition guard (``<= 0`` switches)."""
        m = int(round(x[_M]))
        k = int(round(x[_K]))
        walls = self.plan.prepared[self.plan.quay_of(k)]
        if m == 1:
            return arrival_guard(u[_IN_POSE], walls, self.d_berth)
        if m == 2:
            if k >= self.last:
                return math.inf
            return max(self.plan.scheduled_departure(k) - u[_IN_T], self.min_quay - x[_TM])
        if m == 3:
            if self.unb2:
                return handover_guard(u[_IN_POSE], walls, self.d_switch, self.switch)
            return sw2_guard(u[_IN_POSE], walls, self.d_switch)
        if m == 4:
            p = self.plan.departure_pose(k)
            return max(math.hypot(u[_IN_N] - p[0], u[_IN_E] - p[1]) - self.R_dep, abs(_wrap(u[_IN_PSI] - p[2])) - self.psi_tol)
        if int(round(x[_LEG])) != k:
            return math.inf
        return u[_IN_TO_GO] - self.R_hand

    def jump(self, x, u):
        m = int(round(x[_M]))
        k = int(round(x[_K]))
        q = self.plan.quay_of(k)
        walls = self.plan.prepared[q]
        out = list(x)
        psi = u[_IN_PSI]
        if m == 1:                               # arrival: freeze the DP output (NED), record the wind
            pid, ff = dp_terms(self.plan.gains, u[_IN_POSE], u[_IN_VEL], x[0:3], x[3:6], x[6:9], x[9:12])
            out[_F:_F + 3] = to_ned((pid[0] + ff[0], pid[1] + ff[1], pid[2] + ff[2]), psi)
            out[_WB:_WB + 3] = wind_load_estimate(u[_IN_WIND], psi, self.ff)
        elif m == 2:                             # departure: thesis reset, set-point = departure pose
            if self.unb2:
                out[_F:_F + 3] = berthing_force_ned(x[_TM], x[_F:_F + 3], walls, self.plan.berthing[q])
            if self.reset_distance is not None:
                target = reset_target(u[_IN_POSE], walls, self.reset_distance, heading=self.plan.berths[q][2])
                out[0:9] = settled_state(target)
            out[_R:_R + 3] = self.plan.departure_pose(k)
            out[_LEG] = float(k)
        elif m == 5:                             # hand-over: a new docking, per-docking state reset
            c, s = math.cos(psi), math.sin(psi)
            vel = (c * u[_IN_U] - s * u[_IN_V], s * u[_IN_U] + c * u[_IN_V], u[_IN_R])
            out[0:9] = (u[_IN_N], u[_IN_E], psi) + vel + _ZERO3
            out[9:12] = _ZERO3
            out[_F:_F + 3] = _ZERO3
            out[_WB:_WB + 3] = _ZERO3
            out[_R:_R + 3] = self.plan.berths[self.plan.quay_of(k + 1)]
            out[_K] = k + 1.0
            out[_M] = 1.0
            out[_TM] = 0.0
            return out
        out[_M] = m + 1.0
        out[_TM] = 0.0
        return out

    def subsystem(self, name="ferry"):
        return HybridSubsystem(lambda x, u: self.flow(x, u), lambda x, u: self.jump(x, u),
                               jump_set=Sublevel(lambda x, u: self.guard(x, u), name="ferry"),
                               output=lambda x: self.output(x), state_dim=len(FERRY_STATE),
                               input_dim=len(FERRY_INPUT), output_dim=len(FERRY_OUTPUT),
                               state_names=FERRY_STATE, input_names=FERRY_INPUT, output_names=FERRY_OUTPUT,
                               name=name, lists=True)


class FerryCommand:
    """Memoryless block: the commanded force of the supervisor's mode (body frame, N, N, N m).

    Input: the supervisor's output, the plant signals, the transit block's ``(X, Y, N)``.
    """

    def __init__(self, sup):
        self.sup = sup
        self.plan = sup.plan
        self.n_f = len(FERRY_OUTPUT)
        self.n_p = len(PLANT_OUTPUT)

    def command(self, x, p, tr):
        """Force for supervisor output ``x``, plant signals ``p`` and transit force ``tr``."""
        m = int(round(x[_M]))
        if m == 5:
            return [tr[0], tr[1], tr[2]]
        pid, ff = dp_terms(self.plan.gains, p[_IN_POSE], p[_IN_VEL], x[0:3], x[3:6], x[6:9], x[9:12])
        dp = [pid[0] + ff[0], pid[1] + ff[1], pid[2] + ff[2]]
        if self.sup.dp_active(m):
            return dp
        q = self.plan.quay_of(int(round(x[_K])))
        walls = self.plan.prepared[q]
        psi = p[_IN_PSI]
        if m == 2:
            return list(berthing_force(x[_TM], psi, x[_F:_F + 3], walls, self.plan.berthing[q], yaw_moment=dp[2]))
        ffn = _ZERO3
        if self.sup.ff.enabled:
            ffn = wind_feedforward_ned(wind_load_estimate(p[_IN_WIND], psi, self.sup.ff), x[_WB:_WB + 3])
        return list(unberthing_force(psi, x[_F:_F + 3], ffn, yaw_moment=dp[2]))

    def output(self, x, u):
        nf, np_ = self.n_f, self.n_p
        return self.command(u[0:nf], u[nf:nf + np_], u[nf + np_:nf + np_ + 3])

    def subsystem(self, name="cmd"):
        n = self.n_f + self.n_p + 3
        names = tuple(f"ferry_{s}" for s in FERRY_OUTPUT) + PLANT_OUTPUT.names + ("X_t", "Y_t", "N_t")
        return HybridSubsystem(output=lambda x, u: self.output(x, u), state_dim=0, input_dim=n, output_dim=3,
                               input_names=names, output_names=("X_c", "Y_c", "N_c"), name=name,
                               feedthrough=True, lists=True)


# ------------------------------------------------------------------------------------------
# the controller: blocks, the factory, the loop
# ------------------------------------------------------------------------------------------
def ferry_subsystems(config, plant, source="plant"):
    """The ferry's blocks, their connections and initial states.

    Parameters
    ----------
    config : dict
        A resolved scenario (its ``ferry`` table, :mod:`docking.schema`).
    plant : hybrid.composite.HybridSubsystem
        The plant subsystem the controller runs on (:func:`make_ferry_plant`; its ``model`` gives
        the vessel, its ``pose0`` the moored start).
    source : str
        Name of the block that supplies the plant signals (:data:`docking.layout.PLANT_OUTPUT`).

    Returns
    -------
    blocks : list of HybridSubsystem
        ``ferry, guidance, transit, cmd``.
    connections : dict
        destination -> source, as :func:`hybrid.composite.connect` takes them.
    x0 : dict
        Initial state per block (docking 0, moored at quay A).
    plan : FerryPlan
    """
    model = plant.model
    plan = FerryPlan.from_config(config, model.vessel)
    sup = FerrySupervisor(plan)
    f = plan.ferry
    guid = LOSGuidance(plan.route, f["lookahead"], f["acceptance_radius"])
    tr = TransitController(model.vessel.M, model.vessel.D, plan.transit)
    cmd = FerryCommand(sup)
    blocks = [sup.subsystem(), guid.subsystem(), tr.subsystem(), cmd.subsystem()]
    nf, np_ = len(FERRY_OUTPUT), len(PLANT_OUTPUT)
    s = source
    conn = {
        f"ferry.u[0:{np_}]": f"{s}.y", "ferry.to_go": "guidance.to_go",
        "guidance.N": f"{s}.N", "guidance.E": f"{s}.E", "guidance.leg_cmd": "ferry.leg",
        "transit.u_b": f"{s}.u_b", "transit.v_b": f"{s}.v_b", "transit.r_b": f"{s}.r_b", "transit.psi": f"{s}.psi",
        "transit.chi_d": "guidance.chi_d", "transit.to_go": "guidance.to_go", "transit.active": "ferry.in_transit",
        f"cmd.u[0:{nf}]": "ferry.y", f"cmd.u[{nf}:{nf + np_}]": f"{s}.y",
        f"cmd.u[{nf + np_}:{nf + np_ + 3}]": "transit.y[0:3]",
    }
    pose = tuple(plant.pose0)
    y0 = model.output(list(model.initial_state(pose)))
    wind0 = tuple(y0[PLANT_OUTPUT.slice("Xw", "Nw")])
    x0 = {"ferry": sup.initial_state(pose, wind0), "guidance": guid.initial_state(),
          "transit": tr.initial_state()}
    return blocks, conn, x0, plan


def start_pose(plan, gap=0.02):
    """Moored at quay A: ``gap`` m off each of its walls, at its berth heading (N, E m; psi rad)."""
    b = plan.berths[0]
    return tuple(reset_target(b, plan.prepared[0], gap, heading=b[2]))


_start_pose = start_pose


class _Bundle:
    """Blocks wired into one HybridSubsystem whose input is the plant signals.

    A source block ``src`` outputs the bundle's input (held in ``self._u`` by the bundle's maps
    before they evaluate the inner composite); the inner composite's state (blocks and their jump
    counters) is the bundle's state. Its jump label names the inner blocks that jump.
    """

    def __init__(self, blocks, conn, x0, n_in, in_names, out_block, name):
        self._u = [0.0] * n_in
        src = HybridSubsystem(output=lambda x: self._u, state_dim=0, output_dim=n_in, output_names=in_names,
                              name="src", lists=True)
        self.inner = CompositeSystem([src] + list(blocks), conn, name=f"{name}[inner]", signals="list")
        self.x0 = self.inner.initial_state(**x0)
        self.out_block = out_block
        self.name = name
        self.n_in = n_in
        self.in_names = in_names

    def _set(self, u):
        self._u[:] = u if type(u) is list else list(u)

    def flow(self, x, u):
        self._set(u)
        return np.asarray(self.inner.flow(np.asarray(x, float)), float).tolist()

    def guard(self, x, u):
        self._set(u)
        return self.inner.jump_set.value(np.asarray(x, float), 0.0, 0)

    def jump(self, x, u):
        self._set(u)
        return self.inner.jump(np.asarray(x, float), 0.0, 0).tolist()

    def jump_label(self, x, u):
        self._set(u)
        return self.inner.jump_label(np.asarray(x, float), 0.0, 0)

    def output(self, x, u):
        self._set(u)
        return list(self.inner.outputs(np.asarray(x, float))[self.out_block])

    def subsystem(self):
        return HybridSubsystem(self.flow, self.jump, jump_set=Sublevel(lambda x, u: self.guard(x, u),
                                                                       name=self.name),
                               output=self.output, state_dim=self.inner.dimension, input_dim=self.n_in,
                               output_dim=3, state_names=self.inner.state_names, input_names=self.in_names,
                               output_names=("X_c", "Y_c", "N_c"), name=self.name, feedthrough=True,
                               lists=True, jump_label=self.jump_label)


def ferry_controller(config, plant):
    """The ferry as one plug-in controller: ``(config, plant) -> (HybridSubsystem, x0)``.

    Inputs: the plant signals :data:`docking.layout.PLANT_OUTPUT`; output: the commanded
    force ``(X_c, Y_c, N_c)`` (body frame, N, N, N m), feed-through. Its state is the state of
    the four blocks of :func:`ferry_subsystems` and their jump counters (names
    ``ferry.mode``, ``guidance.wp``, ``transit.phase``, ``ferry.j``, ...); ``x0`` is docking 0,
    moored at quay A. The subsystem's jump label names the inner block that jumped
    (``ferry``, ``guidance``, ``transit``), so ``HybridSolution.jump_labels`` reads
    ``ctrl.guidance`` etc. Attribute ``plan``: the :class:`FerryPlan`.
    """
    blocks, conn, x0, plan = ferry_subsystems(config, plant, source="src")
    b = _Bundle(blocks, conn, x0, len(PLANT_OUTPUT), PLANT_OUTPUT.names, "cmd", "ctrl")
    sub = b.subsystem()
    sub.plan = plan
    sub.bundle = b
    return sub, b.x0


def make_ferry_plant(config):
    """The ferry's plant: :func:`docking.make_plant` on both quays' walls, moored at quay A.

    The run lasts until the timetable's end (:func:`timetable_end`): the plant's ``physical``
    config carries it as ``sim.t_end`` (and the wind record covers it). ``sim.t_end`` of the
    scenario is the longest run allowed (its schema bounds apply); a timetable longer than it is
    refused (:class:`~docking.errors.ConfigError` naming ``sim.t_end`` with the value to set).
    """
    import copy
    from .plant import make_plant
    T = timetable_end(config)
    if T > config["sim"]["t_end"] + 1e-9:
        cap = "" if T <= _schema.T_END_CAP else " and sim.allow_long = true"
        raise ConfigError("sim.t_end", f"must be >= the ferry's timetable end, ferry.first_departure + 2 "
                                       f"ferry.round_trips ferry.headway = {T:g} s; set sim.t_end = {T:g}{cap}, "
                                       f"got {config['sim']['t_end']:g}")
    plan = FerryPlan.from_config(config)
    cfg = copy.deepcopy(config)
    cfg["sim"]["t_end"] = T
    sub = make_plant(cfg, walls=plan.walls[0] + plan.walls[1])
    pose = start_pose(plan)
    sub.pose0, sub.velocity0 = pose, (0.0, 0.0, 0.0)
    sub.x0 = sub.model.initial_state(pose)
    return sub


# ------------------------------------------------------------------------------------------
# signals, metrics, verdict
# ------------------------------------------------------------------------------------------
class _View:
    """What the ferry's metrics read off a :class:`docking.closed_loop.ClosedLoop` (public names)."""

    def __init__(self, loop):
        self.loop = loop
        self.plan = loop.ctrl_subsystem.plan
        self.prefix = loop.ctrl_name + "."
        self.config = loop.physical           # sim.t_end: the timetable's end
        self.plant = loop.plant
        self.system = loop.system


def _view(loop):
    return loop if isinstance(loop, _View) else _View(loop)


def ferry_signals(loop, sol):
    """Arrays over the solution's samples: pose, modes, counters, guidance, forces, contact.

    Keys: ``t, j``; ``N, E, psi, u_b, v_b, r_b``; ``tau`` (produced thrust, (n, 3)); ``mode``
    (1..5, :data:`MODES`), ``k`` (docking), ``leg``, ``wp`` (guidance target), ``phase``
    (transit speed phase); ``Nd, Ed`` (reference); ``counters`` (jump counters per block);
    ``y_e`` (cross-track error in TRANSIT, m); ``penetration``, ``in_contact`` (per wall).
    """
    loop = _view(loop)
    X = np.asarray(sol.x)
    names = loop.system.state_names
    col = lambda n: X[:, names.index(n)]  # noqa: E731
    pre = loop.prefix
    S = {"t": np.asarray(sol.t), "j": np.asarray(sol.j)}
    for n in ("N", "E", "psi", "u_b", "v_b", "r_b"):
        S[n] = col(f"plant.{n}")
    S["tau"] = np.column_stack([col("plant.tau_X"), col("plant.tau_Y"), col("plant.tau_N")])
    S["mode"] = np.rint(col(pre + "ferry.mode")).astype(int)
    S["k"] = np.rint(col(pre + "ferry.k")).astype(int)
    S["leg"] = np.rint(col(pre + "ferry.leg")).astype(int)
    S["wp"] = np.rint(col(pre + "guidance.wp")).astype(int)
    S["phase"] = np.rint(col(pre + "transit.phase")).astype(int)
    S["Nd"], S["Ed"] = col(pre + "ferry.Nd"), col(pre + "ferry.Ed")
    blocks = ("plant", "ferry", "guidance", "transit")
    S["counters"] = {b: np.rint(col(f"{pre if b != 'plant' else ''}{b}.j")).astype(int) for b in blocks}
    route = loop.plan.route
    n = X.shape[0]
    ye = np.zeros(n)
    pen = np.zeros((n, loop.plant.quay.n_walls))
    inc = np.zeros((n, loop.plant.quay.n_walls), dtype=bool)
    ps = loop.system.slice("plant")
    from .guidance import along_cross_track
    for i in range(n):
        if S["mode"][i] == 5:
            pts = route.points(S["leg"][i])
            w = S["wp"][i]
            ye[i] = along_cross_track((S["N"][i], S["E"][i]), pts[w - 1], pts[w])[1]
        xp = X[i, ps].tolist()
        for q, o in enumerate(loop.plant.contact(xp)):
            pen[i, q] = o.penetration
            inc[i, q] = o.in_contact
    S["y_e"] = ye
    S["penetration"] = pen
    S["in_contact"] = inc
    return S


def _first(mask, t):
    idx = np.flatnonzero(mask)
    return float(t[idx[0]]) if idx.size else None


def _integral(t, y):
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t))) if t.size > 1 else 0.0


def docking_metrics(loop, sol, S):
    """Per docking: berthing time, impact speed, max bounce, clear time (and their times).

    Returns a list with one dict per docking ``k`` (0 .. 2 n_trips), SI units, ``None`` where
    the run never got there. Only the walls of the docking's own quay count.
    """
    loop = _view(loop)
    plan = loop.plan
    t, k, mode = S["t"], S["k"], S["mode"]
    n_a = len(plan.walls[0])
    X = np.asarray(sol.x)
    names = loop.system.state_names
    d_sw = loop.config["unberthing"]["switch_distance"]
    clearance = loop.config["criteria"]["recontact_clearance"]
    out = []
    for kk in range(plan.n_dockings):
        q = plan.quay_of(kk)
        cols = list(range(n_a)) if q == 0 else list(range(n_a, n_a + len(plan.walls[1])))
        sel = k == kk
        d = {"docking": kk, "quay": "AB"[q]}
        if not sel.any():
            d.update(reached=False, berthing_time=None, impact_speed=None, max_bounce=None,
                     unberthing_start=None, clear_time=None, clear_duration=None, recontact=False)
            out.append(d)
            continue
        d["reached"] = True
        tk = t[sel]
        d["last_mode"] = MODES[int(mode[sel][-1])]
        d["start"] = float(tk[0])
        d["berthing_time"] = None if kk == 0 else _first(sel & (mode >= 2), t)
        d["berthing_duration"] = None if d["berthing_time"] is None else d["berthing_time"] - d["start"]
        d["unberthing_start"] = _first(sel & (mode >= 3), t)
        t_dep = d["unberthing_start"]
        at_quay = sel & (mode <= 2)
        # impacts: a jump of the contact state of one of this quay's walls into contact
        imp = []
        for c in cols:
            ci, cm = names.index(f"plant.wall{c}.impact_speed"), names.index(f"plant.wall{c}.mode")
            for jk in sol.jump_indices:
                if at_quay[jk] and X[jk, cm] >= 0.5 and (X[jk - 1, cm] < 0.5 or X[jk, ci] != X[jk - 1, ci]) \
                        and X[jk, ci] > 0:
                    imp.append(float(X[jk, ci]))
        d["impact_speed"] = max(imp) if imp else None
        bounce, touched = 0.0, False
        for c in cols:
            ti = _first(at_quay & S["in_contact"][:, c], t)
            if ti is None:
                continue
            touched = True
            m2 = at_quay & (t >= ti)
            bounce = max(bounce, float((-S["penetration"][m2, c]).max()))
        d["max_bounce"] = bounce if touched else None
        d["touched"] = touched
        d["clear_time"] = d["clear_duration"] = None
        d["recontact"] = False
        if t_dep is not None:
            after = (t >= t_dep) & (sel | (k == kk + 1))
            dist = -S["penetration"][:, cols]
            clear = after & np.all(dist >= d_sw - 1e-9, axis=1)
            d["clear_time"] = _first(clear, t)
            if d["clear_time"] is not None:
                d["clear_duration"] = d["clear_time"] - t_dep
            leave = (t >= t_dep) & sel
            for j_, c in enumerate(cols):
                away = _first(leave & (dist[:, j_] >= clearance), t)
                if away is not None and _first(leave & (t > away) & S["in_contact"][:, c], t) is not None:
                    d["recontact"] = True
        out.append(d)
    return out


def leg_metrics(loop, sol, S):
    """Per leg ``k`` (from docking k to docking k+1): times, cross-track error, energy proxy.

    ``transit_time``: time in TRANSIT, s; ``leg_time``: departure to the berthing switch at the
    next quay, s; ``cross_track_max``/``cross_track_rms``: |y_e| over TRANSIT, m (RMS time
    weighted); ``impulse_force`` = integral of sqrt(tau_X^2 + tau_Y^2) dt (N s) and
    ``impulse_moment`` = integral of |tau_N| dt (N m s) of the *produced* thrust over the leg:
    the energy proxy.
    """
    loop = _view(loop)
    plan = loop.plan
    t, k, mode = S["t"], S["k"], S["mode"]
    out = []
    for leg in range(plan.n_dockings - 1):
        d = {"leg": leg, "from": "AB"[plan.quay_of(leg)], "to": "AB"[plan.quay_of(leg + 1)]}
        dep = _first((k == leg) & (mode >= 3), t)
        arr = _first((k == leg + 1) & (mode >= 2), t)
        tr = (k == leg) & (mode == 5)
        t0 = _first(tr, t)
        t1 = _first(k == leg + 1, t)
        d["departure"] = dep
        d["arrival"] = arr
        d["transit_time"] = (t1 - t0) if (t0 is not None and t1 is not None) else None
        d["leg_time"] = (arr - dep) if (arr is not None and dep is not None) else None
        if tr.any():
            ye = np.abs(S["y_e"][tr])
            tt = t[tr]
            d["cross_track_max"] = float(ye.max())
            span = tt[-1] - tt[0]
            d["cross_track_rms"] = float(math.sqrt(_integral(tt, ye ** 2) / span)) if span > 0 else float(ye[0])
        else:
            d["cross_track_max"] = d["cross_track_rms"] = None
        if dep is not None:
            end = arr if arr is not None else float(t[-1])
            m = (t >= dep) & (t <= end)
            tau = S["tau"][m]
            d["impulse_force"] = _integral(t[m], np.hypot(tau[:, 0], tau[:, 1]))
            d["impulse_moment"] = _integral(t[m], np.abs(tau[:, 2]))
        else:
            d["impulse_force"] = d["impulse_moment"] = None
        out.append(d)
    return out


def docking_issues(loop, d):
    """What went wrong at one docking: a list of ``(kind, sentence)``, kind "criteria" or "late"."""
    loop = _view(loop)
    crit = loop.config["criteria"]
    plan = loop.plan
    f = plan.ferry
    kk, name = d["docking"], f"docking {d['docking']} (quay {d['quay']})"
    out = []
    if not d["reached"]:
        return [("criteria", f"{name} never began: the leg before it had not arrived by the end of the "
                             f"schedule ({plan.t_end:g} s)")]
    if kk > 0:
        if d["berthing_time"] is None:
            return [("criteria", f"{name}: never within the berthing distance of its walls")]
        if not d["touched"]:
            out.append(("criteria", f"{name}: never touched the quay"))
        if crit["max_impact_speed"] is not None and d["impact_speed"] is not None \
                and d["impact_speed"] > crit["max_impact_speed"]:
            out.append(("criteria", f"{name}: impact at {d['impact_speed']:.3g} m/s exceeds "
                                    f"{crit['max_impact_speed']:.3g} m/s"))
        if crit["max_bounce"] is not None and d["max_bounce"] is not None and d["max_bounce"] > crit["max_bounce"]:
            out.append(("criteria", f"{name}: moved {d['max_bounce']:.3g} m off a wall at the quay "
                                    f"(allowed {crit['max_bounce']:.3g} m)"))
    if kk < plan.n_dockings - 1:
        if d["unberthing_start"] is None:
            out.append(("criteria", f"{name}: never departed by the end of the schedule ({plan.t_end:g} s)"))
            return out
        late = d["unberthing_start"] - plan.scheduled_departure(kk)
        if late > f["delay_tolerance"]:
            out.append(("late", f"{name} departed {late:.1f} s late (allowed {f['delay_tolerance']:g} s)"))
        if d["clear_duration"] is None or d["clear_duration"] > crit["clear_within"]:
            cd = "never" if d["clear_duration"] is None else f"after {d['clear_duration']:.1f} s"
            out.append(("criteria", f"{name}: cleared the quay {cd} (allowed {crit['clear_within']:g} s)"))
        if crit["no_recontact"] and d["recontact"]:
            out.append(("criteria", f"{name}: re-contact with the quay after leaving it"))
    else:
        due = plan.t_end - f["min_quay_time"]
        if d["berthing_time"] > due:
            out.append(("late", f"{name}: the last arrival at {d['berthing_time']:.1f} s is after {due:.1f} s "
                                f"(end of schedule minus min_quay_time)"))
    return out


def judge(loop, sol, dockings, legs):
    """Whole trip: the thesis's criteria per docking and the schedule.

    Returns ``(success, schedule_kept, first_failed_docking, reason)``: ``success`` when the run
    ended normally and every docking met the criteria (docking/metrics.py: bounce, clearance
    within ``criteria.clear_within``, no re-contact, optional impact speed); ``schedule_kept``
    when also every departure left within ``ferry.delay_tolerance`` of its time and the last
    arrival came ``min_quay_time`` before the end of the schedule. The first docking with any
    problem (criteria or lateness) and its first problem are named.
    """
    loop = _view(loop)
    if sol.termination.value != "T_END":
        reached = [d["docking"] for d in dockings if d["reached"]]
        k = reached[-1] if reached else None
        where = "" if k is None else f" in docking {k} (quay {'AB'[k % 2]})"
        return False, False, k, f"the run ended{where} with {sol.termination}: {sol.message}"
    first = None
    ok = True
    for i, d in enumerate(dockings):
        issues = docking_issues(loop, d)
        if d["reached"] and i + 1 < len(dockings) and not dockings[i + 1]["reached"]:
            issues.append(("criteria", f"docking {d['docking']} (quay {d['quay']}): still in {d['last_mode']} "
                                       f"when the schedule ended ({loop.plan.t_end:g} s), never reached quay "
                                       f"{dockings[i + 1]['quay']}"))
        if issues and first is None:
            first = (d["docking"], issues[0][1])
        if any(kind == "criteria" for kind, _ in issues):
            ok = False
    if first is None:
        return True, True, None, None
    return ok, False, first[0], first[1]


@dataclass
class FerryReport:
    """The ferry's evaluation of one run (``RunResult.details`` of a ferry run).

    Attributes
    ----------
    config : dict
        The physical scenario the run used (``sim.t_end`` = the timetable's end).
    solution : hybrid.solution.HybridSolution
    plan : FerryPlan
    plant : docking.plant.Plant
    signals : dict
        :func:`ferry_signals`.
    dockings, legs : list of dict
        :func:`docking_metrics`, :func:`leg_metrics` (SI units).
    success : bool
        Every docking within the thesis's criteria and the run ended normally.
    schedule_kept : bool
        ... and every departure on time, the last arrival ``min_quay_time`` before the end.
    failed_docking : int or None
    failure : str or None
        The first problem of the first docking that had one.
    """

    config: dict
    solution: object
    plan: FerryPlan
    plant: object
    signals: dict
    dockings: list
    legs: list
    success: bool
    schedule_kept: bool
    failed_docking: int | None
    failure: str | None

    @property
    def vessel(self):
        return self.plant.vessel

    @property
    def modes(self):
        """``[(t, k, mode name), ...]``: every supervisor mode and when it began."""
        S = self.signals
        ph = S["k"] * N_MODES + S["mode"]
        idx = [0] + list(np.flatnonzero(np.diff(ph) != 0) + 1)
        return [(float(S["t"][i]), int(S["k"][i]), MODES[int(S["mode"][i])]) for i in idx]


def _max(rows, key):
    vals = [r[key] for r in rows if r.get(key) is not None]
    return max(vals) if vals else None


def trip_metrics(rep):
    """Whole-trip scalars (``RunResult.metrics`` of a ferry run; a campaign stores them as columns).

    ``dockings_reached`` (of ``2 round_trips + 1``), ``schedule_kept`` and ``criteria_met`` (1/0),
    ``failed_docking`` (index or None), ``max_bounce`` (m), ``max_impact_speed`` (m/s),
    ``max_clear_duration`` (s), ``max_departure_delay`` (s), ``max_cross_track`` (m),
    ``impulse_force`` (N s, sum over the legs), ``last_arrival`` (s).
    """
    dk, lg, plan = rep.dockings, rep.legs, rep.plan
    delays = [d["unberthing_start"] - plan.scheduled_departure(d["docking"]) for d in dk
              if d.get("unberthing_start") is not None]
    arrivals = [d["berthing_time"] for d in dk if d.get("berthing_time") is not None]
    imp = [g["impulse_force"] for g in lg if g.get("impulse_force") is not None]
    return {"dockings_reached": sum(bool(d["reached"]) for d in dk), "dockings": len(dk),
            "schedule_kept": bool(rep.schedule_kept), "criteria_met": bool(rep.success),
            "failed_docking": rep.failed_docking, "max_bounce": _max(dk, "max_bounce"),
            "max_impact_speed": _max(dk, "impact_speed"), "max_clear_duration": _max(dk, "clear_duration"),
            "max_departure_delay": max(delays) if delays else None,
            "max_cross_track": _max(lg, "cross_track_max"), "impulse_force": sum(imp) if imp else None,
            "last_arrival": max(arrivals) if arrivals else None}


def _f(v, fmt, unit=""):
    return "-" if v is None else f"{v:{fmt}}{unit}"


def report_lines(rep):
    """The text ``docking run`` prints for a ferry run: per docking, per leg, the trip verdict."""
    plan = rep.plan
    out = ["dockings (k, quay, berthed at s, impact m/s, max bounce m, departed s (late s), "
           "clear s, recontact):"]
    for d in rep.dockings:
        if not d["reached"]:
            out.append(f"  #{d['docking']} {d['quay']}  never began")
            continue
        late = (None if d.get("unberthing_start") is None
                else d["unberthing_start"] - plan.scheduled_departure(d["docking"]))
        dep = "-" if d.get("unberthing_start") is None else f"{d['unberthing_start']:.1f} ({late:+.1f})"
        out.append(f"  #{d['docking']} {d['quay']}  berthed {_f(d['berthing_time'], '.1f')}  "
                   f"impact {_f(d['impact_speed'], '.3f')}  bounce {_f(d['max_bounce'], '.4f')}  "
                   f"departed {dep}  clear {_f(d['clear_duration'], '.1f')}  "
                   f"recontact {'yes' if d['recontact'] else 'no'}")
    out.append("legs (from -> to, transit s, leg s, cross-track max/rms m, impulse N s / N m s):")
    for g in rep.legs:
        out.append(f"  leg {g['leg']} {g['from']}->{g['to']}  transit {_f(g['transit_time'], '.1f')}  "
                   f"leg {_f(g['leg_time'], '.1f')}  y_e {_f(g['cross_track_max'], '.3f')}/"
                   f"{_f(g['cross_track_rms'], '.3f')}  impulse {_f(g['impulse_force'], '.1f')}/"
                   f"{_f(g['impulse_moment'], '.1f')}")
    n = plan.ferry["round_trips"]
    if rep.schedule_kept:
        out.append(f"trip: {n} round trips, {len(rep.dockings)} dockings: schedule kept, every docking "
                   f"within the criteria")
    else:
        what = "criteria met but the schedule broken" if rep.success else "FAILED"
        out.append(f"trip: {what}; first docking with a problem: #{rep.failed_docking}: {rep.failure}")
    return out


def evaluate(loop, sol, signals=None):
    """The ferry's ``judge`` (:mod:`docking.platform`): per docking, per leg, the trip verdict.

    ``success`` of the run is ``schedule_kept`` (so ``docking run --check`` exits 1 when the
    schedule breaks); ``failed_criterion`` is the kind of the first problem: ``"schedule"`` (a
    late departure or arrival) or ``"criteria"`` (a docking outside the thesis's criteria, or a
    solver stop).
    """
    v = _view(loop)
    S = ferry_signals(v, sol)
    dk = docking_metrics(v, sol, S)
    lg = leg_metrics(v, sol, S)
    ok, kept, first, why = judge(v, sol, dk, lg)
    rep = FerryReport(v.config, sol, v.plan, v.plant, S, dk, lg, ok, kept, first, why)
    extra = {"controller": "ferry", "schedule_kept": bool(kept), "criteria_met": bool(ok),
             "failed_docking": first, "timetable_end": v.plan.t_end,
             "dockings": [{a: _jsonable(b) for a, b in d.items()} for d in dk],
             "legs": [{a: _jsonable(b) for a, b in d.items()} for d in lg]}
    kind = None
    if not kept:                  # the kind of the first problem: a late departure or arrival, or the rest
        kind = "criteria"
        if sol.termination.value == "T_END" and first is not None:
            issues = docking_issues(v, dk[first])
            if issues and issues[0][0] == "late":
                kind = "schedule"
    return {"metrics": trip_metrics(rep), "success": kept, "failed_criterion": kind,
            "failure": why, "extra": extra, "report": report_lines(rep), "details": rep}


def _plot(res):
    from .ferry_plots import plot_route
    return plot_route(res)


def _animate(res, path):
    from .ferry_plots import animate
    return animate(res, path)


#: The ferry as the platform's controller ``"ferry"`` (registered beside ``"thesis"``).
FERRY = _platform.Controller(
    ferry_controller, modes=MODE_NAMES, mode_state="ferry.mode",
    phases={"berthed": "QUAY", "departed": "UNBERTH", "handover": "DEPART"},
    reference=("ferry.Nd", "ferry.Ed", "ferry.psid"), name="ferry",
    description="autonomous ferry (issue 13): round trips between two quays, LOS transit, thesis docking",
    make_plant=make_ferry_plant, judge=evaluate, plot=_plot, animate=_animate)
from . import closed_loop as _closed_loop  # noqa: E402,F401 - registers "thesis" first: a fixed order of the built-ins
from . import registry as _registry  # noqa: E402
_registry.CONTROLLERS.register("ferry", FERRY)


def run_ferry(scenario="ferry_shuttle", overrides=None, **solve_options):
    """:func:`docking.run` with the ferry controller; returns the :class:`docking.api.RunResult`
    (``details``: the :class:`FerryReport`)."""
    from .api import run
    return run(scenario, overrides, controller="ferry", **solve_options)


def check_mode_order(k, mode, n_dockings):
    """Check a sequence of supervisor (docking, mode) samples against the stated trip order.

    ``k``, ``mode``: integer arrays over the samples. Returns ``None`` if the order holds (the
    phase ``5 k + m`` starts at ``5*0 + 2`` and rises by exactly one at every change, never
    beyond ``5 (n_dockings - 1) + 2``), else a sentence saying where it breaks.
    """
    ph = np.asarray(k) * N_MODES + np.asarray(mode)
    if ph.size == 0:
        return "no samples"
    if ph[0] != 2:
        return f"starts in docking {k[0]} mode {mode[0]}, not docking 0 in QUAY"
    steps = np.diff(ph)
    bad = np.flatnonzero((steps != 0) & (steps != 1))
    if bad.size:
        i = int(bad[0])
        return (f"sample {i + 1}: docking {k[i]} {MODES.get(int(mode[i]), mode[i])} -> docking {k[i + 1]} "
                f"{MODES.get(int(mode[i + 1]), mode[i + 1])} skips or goes back")
    if ph.max() > N_MODES * (n_dockings - 1) + 2:
        return f"goes beyond QUAY of the last docking {n_dockings - 1}"
    if np.any((np.asarray(mode) < 1) | (np.asarray(mode) > N_MODES)):
        return "a mode outside 1..5"
    return None
