"""The mode-based docking controller as one hybrid subsystem (Steinsvik 2019, ch. 4).

Modes, the supervisor signal ``sup`` (thesis Table 4.1, Figure 4.6):

=====  ======================  ====================================================
 sup    UNB1                    UNB2
=====  ======================  ====================================================
  1     DP (2.14)-(2.18)        DP
  2     berthing/quayside (4.3)-(4.6): DP output frozen at the switch + bias ramp
  3     DP on the reset          constant force -tau_b (4.8) (+ wind feed-forward
        reference (4.7)          (4.9)-(4.10)) until the hand-over criterion
  4     --                       DP
=====  ======================  ====================================================

Jumps, each guarded by the current ``sup`` and each raising it by one, so the
mode never goes back and cannot chatter (docs/design.md §5):

1. arrival ``1 -> 2``: within ``berth_switch_distance`` of every wall. Freeze the
   DP output (in NED, thesis A6/A10), record the wind load (NED), start the
   bias clock.
2. departure ``2 -> 3``: ``quay_time`` after arrival (or at the external
   ``departure_time``). Reset the reference model to the point at
   ``reset_distance`` from every wall, settled (section 4.3), and set its
   set-point to the final pose. UNB2 stores the berthing force at departure,
   ``tau_b``, which it then reverses.
3. hand-over ``3 -> 4`` (UNB2 only): SW1 (any wall cleared by
   ``switch_distance``) or SW2 (all walls cleared).

Events that keep ``sup``: the arrival at the quay and hold-lost flags (``sup = 2``), and with
``turn="when_clear"`` the turn of the set-point heading to the final pose's once every wall
is cleared by ``switch_distance`` (``sup = 3, 4``).

Controller state (23 floats), after the thesis's Simulink blocks:

==========  =====================================================================
 0..8        reference model (eta_d, eta_d', eta_d''), NED  (docking.reference)
 9..11       PID integrator z (NED, m s, m s, rad s), integrating in DP only (4.1)
 12          sup (1..4, held as a float)
 13          time in the current mode, s
 14..16      frozen force, NED: DP output at arrival; from departure on, UNB2's
             tau_b (N, N, N m)
 17..19      wind load estimate at arrival, NED (N, N, N m)
 20..22      reference set-point r (N, E, psi)
==========  =====================================================================

Input ``u`` (from the plant or the observer): ``N, E, psi, u, v, r, t, X_w, Y_w, N_w, tau_X,
tau_Y`` (pose, body velocity, clock, body-frame wind load, produced thrust).

Yaw at the quay and during UNB2: the thesis freezes (or reverses) the whole DP
output, yaw included. The quay model acts at the centre of gravity, so a frozen
non-zero yaw moment turns the moored vessel, and in the thesis's own figures the
vessel turns during UNB2; both need the heading controlled. We therefore keep the
DP yaw channel active in modes 2 and 3 (docs/thesis-notes.md A10).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hybrid.sets import Sublevel

from .kinematics import to_body, to_ned, wrap_angle
from .controllers import (BerthingParams, WindFeedforwardParams, arrival_guard, berthing_force_ned,
                          dp_terms_flat, prepare_walls, reset_target, sw2_guard, wall_distances,
                          wind_load_estimate)
from .errors import check_choice
from .layout import Layout
from .reference import ReferenceParams, reference_rhs, settled_state
from .unberthing import get_method

__all__ = ["DockingController", "AbortParams", "ABORT_CAUSES", "CTRL_STATE", "CTRL_INPUT", "CTRL_LAYOUT"]

#: The thesis controller's state (the table above), by name and unit.
CTRL_LAYOUT = Layout((
    ("Nd", "m", "reference north"), ("Ed", "m", "reference east"), ("psid", "rad", "reference heading"),
    ("Nd_dot", "m/s", "reference velocity, north"), ("Ed_dot", "m/s", "reference velocity, east"),
    ("psid_dot", "rad/s", "reference yaw rate"),
    ("Nd_ddot", "m/s^2", "reference acceleration, north"), ("Ed_ddot", "m/s^2", "reference acceleration, east"),
    ("psid_ddot", "rad/s^2", "reference yaw acceleration"),
    ("zN", "m s", "PID integrator, north"), ("zE", "m s", "PID integrator, east"),
    ("zpsi", "rad s", "PID integrator, heading"),
    ("sup", "", "supervisor mode, 1.. (thesis Table 4.1)"), ("t_mode", "s", "time in the current mode"),
    ("fN", "N", "frozen force, north"), ("fE", "N", "frozen force, east"), ("fpsi", "N m", "frozen moment"),
    ("wbN", "N", "wind load at arrival, north"), ("wbE", "N", "wind load at arrival, east"),
    ("wbpsi", "N m", "wind moment at arrival"),
    ("rN", "m", "set-point north"), ("rE", "m", "set-point east"), ("rpsi", "rad", "set-point heading"),
    ("t_bias", "s", "bias clock t of (4.4): from arrival at the quay (or from the berthing switch)"),
    ("at_quay", "", "1 once the vessel is at the quay (first contact with a wall), else 0"),
    ("hold_lost", "", "1 once the quayside force needed to hold exceeds the thrust limit, else 0"),
    ("t_dep", "s", "time of departure (sup 2 -> 3)"),
    ("depN", "m", "north position at departure"), ("depE", "m", "east position at departure"),
    ("abort_cause", "", "0 none; 1 re-contact too fast, 2 slid along the quay, 3 not clear in time"),
))
CTRL_STATE = CTRL_LAYOUT.names
#: The plant signals (docking.layout.PLANT_OUTPUT names) the thesis controller reads.
CTRL_INPUT = ("N", "E", "psi", "u_b", "v_b", "r_b", "t", "Xw", "Yw", "Nw", "tau_X", "tau_Y")

_I_SUP, _I_TM, _I_F, _I_WB, _I_R = (CTRL_LAYOUT.sup, CTRL_LAYOUT.t_mode, CTRL_LAYOUT.fN, CTRL_LAYOUT.wbN,
                                    CTRL_LAYOUT.rN)
_ZERO3 = (0.0, 0.0, 0.0)
_TAIL = (0.0, 1.0) + (0.0,) * 9
_I_TB, _I_AQ, _I_HL, _I_TD, _I_DN, _I_DE, _I_AC = (CTRL_LAYOUT.index(n) for n in (
    "t_bias", "at_quay", "hold_lost", "t_dep", "depN", "depE", "abort_cause"))
_ZERO7 = (0.0,) * 7
# the flow's states 9.. (integrator, sup, t_mode, memories, bias clock, ...) outside DP:
# integrator held, time in mode' = 1, the bias clock stopped or running
_HELD = _ZERO3 + _TAIL + _ZERO7
_HELD_CLOCK = _ZERO3 + _TAIL + (1.0,) + _ZERO7[1:]
# in DP (after the integrator's three derivatives)
_DP_TAIL = _TAIL + _ZERO7

#: Fraction of the thrust limit the produced thrust must reach (with the demand beyond the limit)
#: for the supervisor to report that it cannot hold at the quay.
HOLD_LOST_LEVEL = 0.99

#: ``abort_cause`` codes -> the ``aborted`` metric's cause.
ABORT_CAUSES = {1: "re-contact", 2: "slide", 3: "not clear"}


@dataclass(frozen=True)
class AbortParams:
    """When unberthing has gone wrong, and where the safe mode holds the vessel (issue 10, ours).

    The thesis has no abort; these are our choices, at the vessel's scale (Froude-scaled with it).

    Parameters
    ----------
    enabled : bool
    recontact_speed : float
        m/s: abort when, after departure, the vessel heads into a wall at this normal speed or more
        and would reach it within ``lookahead`` s (or touches it). Default 0.01 m/s at 1:30
        (0.055 m/s full scale): below a berthing impact, so an unberthing never hits harder than
        the berthing did.
    lookahead : float
        s, see ``recontact_speed``.
    slide_distance : float
        m: abort when, after departure, the vessel has slid this far along a wall it touches.
    clear_within : float
        s: abort when the vessel is not ``switch_distance`` clear of every wall this long after
        departure.
    standoff : float
        m: the safe mode is DP at the pose at abort moved (least-norm, along the wall normals) to
        this distance from every wall nearer than it.
    contact_band : float
        m: within this distance of a wall the vessel counts as touching it for the slide check
        (the scenario's ``criteria.recontact_clearance``).
    """

    enabled: bool = True
    recontact_speed: float = 0.01
    lookahead: float = 2.0
    slide_distance: float = 0.5
    clear_within: float = 60.0
    standoff: float = 1.0
    contact_band: float = 0.05


def _standoff_point(eta, walls, distance):
    """The safe mode's set-point (N, E, psi): :func:`docking.controllers.reset_target` on the walls
    nearer to ``eta`` than ``distance`` (the position nearest to ``eta`` at ``distance`` from each of
    them), at ``eta``'s heading; ``eta`` itself if no wall is that near."""
    near = tuple(w for w, d in zip(walls, wall_distances(eta, walls)) if d < distance)
    if not near:
        return (float(eta[0]), float(eta[1]), eta[2])
    return reset_target(eta, near, distance)


def _off_walls(eta, walls, distance):
    """Position ``distance`` further from every wall than ``eta`` (least-norm move along the normals)."""
    rows = [(w[2], w[3]) for w in walls]
    delta = np.linalg.pinv(np.array(rows)) @ np.full(len(rows), -float(distance))
    return (float(eta[0] + delta[0]), float(eta[1] + delta[1]))


class DockingController:
    """The hybrid controller: reference model, DP, berthing, unberthing, supervisor.

    Parameters
    ----------
    gains : docking.controllers.DPGains
    reference : docking.reference.ReferenceParams
    walls : sequence of docking.quay.Wall
    berth, final : 3 floats
        Set-points (N, E, psi) in NED, m, m, rad.
    berth_switch_distance : float
        m (thesis Table 5.1: 0.5).
    quay_time : float
        s at the quay before departure, counted from the berthing switch (Table 5.1: 100 s "from
        berthing initialisation").
    departure_time : float or None
        Absolute time of an external departure signal, s; replaces quay_time.
    berthing : docking.controllers.BerthingParams
    method : str or docking.unberthing.UnberthingMethod
        A registered unberthing method (``docking.registry.UNBERTHING_METHODS``: UNB1, UNB2).
    reset_distance : float or None
        m from every wall (Table 5.1: 0.5 or 0.1); None: no reset.
    switch, switch_distance
        UNB2 hand-over criterion ("SW1" | "SW2") and distance (m, 0.5).
    feedforward : docking.controllers.WindFeedforwardParams
    adaptive_reset : bool
        UNB1 only: choose the reset distance per wall from the wind load
        measured at departure (thesis section 6.2, not built there):
        ``d_i = d_0 + max(0, w_i) / K_p``, with ``w_i`` the wind load
        component into wall i, ``K_p`` the smaller translational proportional
        gain and ``d_0 = reset_distance`` (0.1 m if None, the thesis's calm-water
        best). The DP then pulls off the quay with ``K_p d_0`` net of the wind.
    tau_max : 3 floats or None
        Thrust limits (N, N, N m), for the hold-lost report; None: never reported.
    bias_clock : {"arrival", "switch"}
        Where the t of (4.4) starts: ``"arrival"`` (thesis: "t is reset to 0 when the vessel is
        at quay"; here: the first time the measured position is at a wall, distance <= 0) or
        ``"switch"`` (the berthing switch; ours before issue 10).
    hold : bool
        At the quay, add the negated change of the estimated environmental load since the
        berthing switch (components pushing onto a wall left out), so the vessel stays in
        contact up to the thrust limit (ours, issue 10; the thesis's force is constant).
    keep_compensation : bool
        UNB2 reverses only the push of tau_b and keeps the wind compensation of the berthing
        switch, ``-(tau_b + w_b) - w_b`` (section 4.5: "the ability of unberthing in the same
        weather"); False: the literal ``-tau_b`` of (4.8), which with wind at berthing pushes
        the vessel onto the quay.
    reset_from : {"pose", "quay"}
        The reset target: ``reset_distance`` further off every wall than the actual pose at
        departure (thesis 4.3's "path ... depending on the actual position"), or the fixed
        point at ``reset_distance`` from the walls (the thesis's secondary reference model).
    abort : AbortParams or None
    env_load : callable or None
        ``env_load(ul) -> (X, Y, N)`` body-frame estimate of loads other than the wind (the
        current), added to the wind estimate for holding and the UNB2 feed-forward.
    hull : sequence of (x, y) or None
        Body-frame outline vertices (m) the quay acts on (``quay.model = "hull"``): the
        distances of every rule are then the hull's (:meth:`walls_at`); None: a point vessel.
    turn : {"at_departure", "when_clear"}
        When the set-point heading turns to ``final``'s: at the departure jump (thesis 4.3), or
        once every wall is cleared by ``switch_distance`` (the ``turn`` event, which leaves
        ``sup`` as it is; until then the set-point keeps the departure's heading). Ours, for a
        hull at a corner berth (docs/hull-contact.md).
    """

    def __init__(self, gains, reference, walls, berth, final, *, berth_switch_distance=0.5,
                 quay_time=100.0, departure_time=None, berthing=None, method="UNB1", reset_distance=None,
                 switch="SW1", switch_distance=0.5, feedforward=None, adaptive_reset=False, tau_max=None,
                 bias_clock="arrival", hold=True, keep_compensation=True, reset_from="pose", abort=None,
                 env_load=None, hull=None, turn="at_departure"):
        self.gains = gains
        self.reference = reference if reference is not None else ReferenceParams()
        self.walls_obj = tuple(walls)
        self.walls = prepare_walls(walls)
        self.hull = None if hull is None else tuple((float(x), float(y)) for x, y in hull)
        self.berth = tuple(float(v) for v in berth)
        self.final = tuple(float(v) for v in final)
        self.d_berth = float(berth_switch_distance)
        self.quay_time = float(quay_time)
        self.departure_time = None if departure_time is None else float(departure_time)
        self.berthing = berthing if berthing is not None else BerthingParams()
        self.unberthing = get_method(method)
        self.method = self.unberthing.name
        self.reset_distance = reset_distance
        self.switch = switch
        self.d_switch = float(switch_distance)
        self.ff = feedforward if feedforward is not None else WindFeedforwardParams()
        self.adaptive_reset = bool(adaptive_reset)
        self.kp_min = min(gains.Kp[0][0], gains.Kp[1][1])
        self.tau_max = None if tau_max is None else tuple(float(v) for v in tau_max)
        check_choice("berthing.bias_clock", bias_clock, ("arrival", "switch"))
        check_choice("unberthing.reset_from", reset_from, ("pose", "quay"))
        check_choice("unberthing.turn", turn, ("at_departure", "when_clear"))
        self.turn_when_clear = turn == "when_clear"
        self.bias_clock = bias_clock
        self.hold = bool(hold)
        self.keep_compensation = bool(keep_compensation)
        self.reset_from = reset_from
        self.abort = abort if abort is not None else AbortParams(enabled=False)
        self.env_load = env_load
        self.n_modes = len(self.unberthing.mode_names())
        self.abort_mode = self.n_modes              # the abort mode is the last one

    # -- layout ------------------------------------------------------------------------
    state_names = CTRL_STATE
    input_names = CTRL_INPUT
    I_SUP, I_TM, I_F, I_WB, I_R, I_TB = _I_SUP, _I_TM, _I_F, _I_WB, _I_R, _I_TB

    @property
    def mode_names(self):
        """Names of the modes ``sup = 1, 2, ...`` with this unberthing method (abort last)."""
        return self.unberthing.mode_names()

    def initial_state(self, pose):
        x = [0.0] * len(CTRL_STATE)
        x[0:9] = settled_state(pose)
        x[_I_SUP] = 1.0
        x[_I_R:_I_R + 3] = self.berth
        return np.array(x)

    # -- environment estimate ------------------------------------------------------------
    def env_estimate(self, ul):
        """Estimated environmental load in NED (wind reading + ``env_load``), N, N, N m."""
        psi = ul[2]
        w = wind_load_estimate(ul[7:10], psi, self.ff)
        if self.env_load is None:
            return w
        c = to_ned(self.env_load(ul), psi)
        return (w[0] + c[0], w[1] + c[1], w[2] + c[2])

    def hold_force_ned(self, xl, ul):
        """The holding term at the quay (NED): the negated load change since the berthing switch,
        without the components that push onto a wall (those hold the vessel in contact)."""
        if not self.hold:
            return _ZERO3
        wbn, wbe = xl[_I_WB], xl[_I_WB + 1]
        if self.env_load is None and ul[7] == 0.0 and ul[8] == 0.0 and wbn == 0.0 and wbe == 0.0 \
                and self.ff.bias[0] == 0.0 and self.ff.bias[1] == 0.0:
            return _ZERO3               # no load now, none at berthing: nothing to counter
        w = self.env_estimate(ul)
        cn, ce = -(w[0] - wbn), -(w[1] - wbe)
        for (_n0, _e0, c, s, _b) in self.walls:
            k = cn * c + ce * s
            if k < 0.0:                 # the load pushes onto this wall: let it
                cn -= k * c
                ce -= k * s
        return (cn, ce, 0.0)

    def quayside_force(self, xl, ul, dp_yaw):
        """The berthing/quayside command (4.3)-(4.6) + holding, body frame."""
        psi = ul[2]
        f = berthing_force_ned(xl[_I_TB], xl[_I_F:_I_F + 3], self.walls, self.berthing)
        h = self.hold_force_ned(xl, ul)
        return to_body((f[0] + h[0], f[1] + h[1], dp_yaw), psi)

    # -- control law ---------------------------------------------------------------------
    def _dp_active(self, sup):
        if sup == 1 or sup == self.abort_mode:
            return True
        if sup == 2:
            return False
        if sup == 3:
            return self.unberthing.dp_active
        return True                        # after a hand-over

    def command(self, xl, ul):
        """Commanded generalised force (body frame) and the DP output, both 3-tuples."""
        pid, ff = dp_terms_flat(self.gains, ul, xl)
        dp = (pid[0] + ff[0], pid[1] + ff[1], pid[2] + ff[2])
        sup = round(xl[_I_SUP])
        if sup == 2:                       # never DP (the abort mode is 3 or later)
            return self.quayside_force(xl, ul, dp[2]), dp
        if self._dp_active(sup):
            return dp, dp
        # sup 3 with a method that does not run DP (UNB2: reverse the force held at departure)
        return self.unberthing.force(self, xl, ul, dp), dp

    def output(self, x, u):
        xl = x if type(x) is list else x.tolist()
        ul = u if type(u) is list else u.tolist()
        return list(self.command(xl, ul)[0])

    def flow(self, x, u):
        xl = x if type(x) is list else x.tolist()
        ul = u if type(u) is list else u.tolist()
        ref = reference_rhs(self.reference, xl[_I_R:_I_R + 3], xl)
        sup = round(xl[_I_SUP])
        if sup == 2:
            if self.bias_clock == "switch" or xl[_I_AQ] > 0.5:
                return [*ref, *_HELD_CLOCK]         # the bias clock runs
            return [*ref, *_HELD]
        if self._dp_active(sup):
            # integrator' = eta - eta_d; sup' = 0, time in mode' = 1, memories' = 0
            return [*ref, ul[0] - xl[0], ul[1] - xl[1], wrap_angle(ul[2] - xl[2]), *_DP_TAIL]
        return [*ref, *_HELD]

    # -- supervisor ------------------------------------------------------------------------
    def _guards(self, xl, ul, events=None):
        """Values ``h`` of the guards of the events enabled now; ``h <= 0`` fires (each continuous
        in x, u). With a list ``events``, the events' names are appended to it in the same order."""
        sup = int(round(xl[_I_SUP]))
        if sup == 1:
            if events is not None:
                events.append("next")
            return [arrival_guard(ul, self.walls_at(ul[2]), self.d_berth)]
        if sup == 2:
            if self.departure_time is not None:
                out = [self.departure_time - ul[6]]
            else:
                out = [self.quay_time - xl[_I_TM]]
            if events is not None:
                events.append("next")
            if xl[_I_AQ] < 0.5:
                out.append(min(wall_distances(ul, self.walls_at(ul[2]))))
                if events is not None:
                    events.append("at_quay")
            elif self.tau_max is not None and xl[_I_HL] < 0.5:
                # the demand exceeds the limit and the produced thrust (a lagged state, so the guard
                # is continuous in t even where the wind steps on) has reached 99 % of it
                # (the conditional expressions are max(a, b) as the builtin evaluates it)
                tm0, tm1 = self.tau_max[0], self.tau_max[1]
                c = self.quayside_force(xl, ul, 0.0)
                a, b = abs(c[0]) / tm0, abs(c[1]) / tm1
                demand = b if b > a else a
                a, b = abs(ul[10]) / tm0, abs(ul[11]) / tm1
                produced = b if b > a else a
                a, b = 1.0 - demand, HOLD_LOST_LEVEL - produced
                out.append(b if b > a else a)
                if events is not None:
                    events.append("hold_lost")
            return out
        out = []
        if sup < self.abort_mode:
            if sup == 3:
                out.append(self.unberthing.handover_guard(self, xl, ul))
                if events is not None:
                    events.append("next")
            if self.abort.enabled:
                self._abort_guards(xl, ul, out, events)
            if self.turn_when_clear and xl[_I_R + 2] != self.final[2]:
                # unberthing.turn = when_clear: the set-point heading turns once every wall is cleared
                out.append(sw2_guard(ul[0:3], self.walls_at(ul[2]), self.d_switch))
                if events is not None:
                    events.append("turn")
        return out

    def _abort_guards(self, xl, ul, out, events):
        """Append the abort guards' values to ``out`` (and, with a list ``events``, their names).

        The conditional expressions are ``max(a, b)`` / ``min(a, b)`` as the builtins evaluate them."""
        a = self.abort
        lookahead, v_rec = a.lookahead, a.recontact_speed
        band, slide = a.contact_band, a.slide_distance
        n, e, psi = ul[0], ul[1], ul[2]
        dn, de = xl[_I_DN], xl[_I_DE]
        c, s = math.cos(psi), math.sin(psi)
        vn = c * ul[3] - s * ul[4]
        ve = s * ul[3] + c * ul[4]
        dmin = math.inf
        for (n0, e0, cb, sb, _b) in self.walls_at(psi):
            dist = -((n - n0) * cb + (e - e0) * sb)
            if dist < dmin:
                dmin = dist
            v_in = vn * cb + ve * sb                      # normal speed into this wall
            # heading into the wall faster than recontact_speed and within lookahead of it
            h1 = dist - (0.0 if 0.0 > v_in else v_in) * lookahead
            h2 = v_rec - v_in
            out.append(h2 if h2 > h1 else h1)
            # slid along a wall it touches
            h1 = dist - band
            h2 = slide - abs(-(n - dn) * sb + (e - de) * cb)
            out.append(h2 if h2 > h1 else h1)
        h1 = a.clear_within - (ul[6] - xl[_I_TD])
        h2 = dmin - self.d_switch
        out.append(h2 if h2 > h1 else h1)
        if events is not None:
            events.extend(("abort1", "abort2") * len(self.walls))
            events.append("abort3")

    def transition_guard(self, x, u):
        """The smallest guard of the events enabled now: ``<= 0`` jumps (continuous in x, u)."""
        xl = x if isinstance(x, list) else x.tolist()
        ul = u if isinstance(u, list) else u.tolist()
        g = self._guards(xl, ul)
        if not g:
            return math.inf
        if len(g) == 1:
            return g[0]
        return min(g)

    def jump_set(self):
        """D over (x, u): an event of the current mode is due."""
        return Sublevel(self.transition_guard, name="supervisor")

    def jump(self, x, u):
        xl = x if type(x) is list else x.tolist()
        ul = u if type(u) is list else u.tolist()
        sup = int(round(xl[_I_SUP]))
        out = list(xl)
        events = []
        g = self._guards(xl, ul, events)
        event = events[g.index(min(g))] if g else "next"
        psi = ul[2]
        if event == "at_quay":
            out[_I_AQ] = 1.0
            return np.array(out)
        if event == "hold_lost":
            out[_I_HL] = 1.0
            return np.array(out)
        if event == "turn":
            out[_I_R + 2] = self.final[2]
            return np.array(out)
        if event.startswith("abort"):
            out[_I_AC] = float(event[-1])
            out[_I_SUP] = float(self.abort_mode)
            out[_I_TM] = 0.0
            out[0:9] = settled_state((ul[0], ul[1], psi))
            out[_I_R:_I_R + 3] = _standoff_point(ul, self.walls_at(psi), self.abort.standoff)
            return np.array(out)
        if sup == 1:                     # arrival: freeze DP output, record the environment
            pid, ff = dp_terms_flat(self.gains, ul, xl)
            out[_I_F:_I_F + 3] = to_ned((pid[0] + ff[0], pid[1] + ff[1], pid[2] + ff[2]), psi)
            out[_I_WB:_I_WB + 3] = self.env_estimate(ul)
        elif sup == 2:                   # departure
            out[_I_F:_I_F + 3] = self.unberthing.on_departure(self, xl, xl[_I_F:_I_F + 3])
            target = self._reset_target(ul, psi)
            if target is not None:
                out[0:9] = settled_state(target)
            out[_I_R:_I_R + 3] = self.final
            if self.turn_when_clear:      # keep the departure's heading until clear (the turn event)
                out[_I_R + 2] = target[2] if target is not None else psi
            out[_I_TD] = ul[6]
            out[_I_DN], out[_I_DE] = ul[0], ul[1]
        out[_I_SUP] = sup + 1.0
        out[_I_TM] = 0.0
        return np.array(out)

    def _reset_target(self, ul, psi):
        eta = ul[0:3]
        if self.adaptive_reset:
            d0 = 0.1 if self.reset_distance is None else self.reset_distance
            w = to_ned(ul[7:10], psi)
            # per-wall distance: calm-water distance plus what the wind into that wall costs the P gain
            rows, rhs = [], []
            for (n0, e0, c, s, _b) in self.walls_at(self.berth[2]):
                push = max(0.0, w[0] * c + w[1] * s)
                d = d0 + push / self.kp_min
                rows.append((c, s))
                rhs.append(-d - ((eta[0] - n0) * c + (eta[1] - e0) * s))
            delta = np.linalg.pinv(np.array(rows)) @ np.array(rhs)
            return (eta[0] + float(delta[0]), eta[1] + float(delta[1]), self.berth[2])
        if self.reset_distance is None:
            return None
        if self.reset_from == "pose":
            return _off_walls(eta, self.walls, self.reset_distance) + (float(psi),)
        return reset_target(eta, self.walls_at(self.berth[2]), self.reset_distance, heading=self.berth[2])

    def walls_at(self, psi):
        """The walls as the supervisor's distances see them at heading ``psi`` [rad].

        Without a hull (every point-vessel contact model) ``self.walls``, the thesis's: distances
        are the reference point's. With ``hull`` (body-frame outline vertices; the ``hull`` contact
        model, whose quay acts on the outline) each wall is moved towards the vessel by the hull's
        reach past the reference point along its normal, so that the reference point's distance to
        the moved wall is the hull's distance to the wall (its nearest vertex's; continuous in psi).
        """
        if self.hull is None:
            return self.walls
        c, s = math.cos(psi), math.sin(psi)
        out = []
        for (n0, e0, cb, sb, b) in self.walls:
            reach = max((x * c - y * s) * cb + (x * s + y * c) * sb for x, y in self.hull)
            out.append((n0 - reach * cb, e0 - reach * sb, cb, sb, b))
        return tuple(out)

    # -- post-processing helpers ----------------------------------------------------------
    def mode(self, x):
        return int(round(float(x[_I_SUP])))
