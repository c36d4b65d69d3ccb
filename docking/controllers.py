"""The controller bank of the mode-based docking controller (Steinsvik 2019, ch. 4).

Pure functions on plain floats; each cites its equation. Frames: poses and
reference states in NED (N, E, psi); velocities and forces in the body frame
(x bow, y starboard); ``R(psi)`` maps body -> NED (thesis 2.2), so a NED force
``f`` is ``R(psi)^T f`` in the body frame. Thesis typos and sign questions are
discussed in ``docs/thesis-notes.md`` (A1...A19); the readings chosen here are
noted where they matter.

Contents
--------
DP (2.14)-(2.18), (4.1)
    :class:`DPGains`, :func:`dp_gains` (pole placement), :func:`dp_terms`,
    :func:`dp_terms_flat`, :func:`dp_control`, :func:`integrator_derivative`.
Berthing and quayside (4.2)-(4.6)
    :class:`BerthingParams`, :func:`bias_ned`, :func:`berthing_force_ned`,
    :func:`berthing_force`, :func:`to_ned`, :func:`to_body`.
Unberthing (4.7)-(4.10)
    :func:`reset_target` (the reset of section 4.3), :func:`unberthing_force`
    (UNB2, 4.8-4.9), :class:`WindFeedforwardParams`, :func:`wind_load_estimate`,
    :func:`wind_feedforward_ned`.
Switching guards (section 4.4), signed, ``h <= 0`` means "switch"
    :func:`prepare_walls`, :func:`wall_distances`, :func:`arrival_guard`,
    :func:`sw1_guard`, :func:`sw2_guard`, :func:`handover_guard`.

Walls. A wall is ``((N, E), beta)`` (or an object with ``.point`` and
``.beta``): a point on the wall line and ``beta``, the direction *into* the
quay (NED, rad). Penetration ``p = ((N, E) - point) . (cos beta, sin beta)``,
distance to the wall ``-p``. The thesis corner is ``((3, 5), 0)`` and
``((3, 5), pi/2)``: walls N = 3 and E = 5, the vessel berths at N < 3, E < 5.

PID integrator state (3 states, NED): ``z = integral of eta - eta_d`` with the
heading error wrapped, ``z' = eta~`` in DP and ``z' = 0`` outside DP (4.1);
units m s, m s, rad s.

Default DP tuning for Cybership 3 (our proposal, the thesis gives none):
``omega_n = 0.3`` rad/s, ``zeta = 1`` in every DOF; see
``docs/thesis-notes.md`` section 7.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from docking.errors import (ConfigError, check_choice, check_finite, check_matrix3, check_nonnegative,
                            check_positive, check_triple)
from docking.kinematics import to_body, to_ned, wrap_angle  # noqa: F401  (re-exported, docking.kinematics owns them)

__all__ = [
    "DEFAULT_DP_OMEGA_N",
    "DEFAULT_DP_ZETA",
    "DPGains",
    "dp_gains",
    "dp_terms",
    "dp_terms_flat",
    "dp_control",
    "integrator_derivative",
    "BerthingParams",
    "bias_ned",
    "thesis_bias",
    "berthing_force_ned",
    "berthing_force",
    "to_ned",
    "to_body",
    "reset_target",
    "WindFeedforwardParams",
    "wind_load_estimate",
    "wind_feedforward_ned",
    "unberthing_force",
    "prepare_walls",
    "wall_distances",
    "arrival_guard",
    "sw1_guard",
    "sw2_guard",
    "handover_guard",
    "wrap_angle",
]

#: DP closed-loop natural frequency for Cybership 3 (rad/s), our proposal.
DEFAULT_DP_OMEGA_N = 0.3
#: DP closed-loop relative damping, our proposal.
DEFAULT_DP_ZETA = 1.0



# ---------------------------------------------------------------------------
# small 3x3 helpers on tuples (no per-call numpy in the hot path)
# ---------------------------------------------------------------------------

def _matrix3(field, m):
    return tuple(tuple(row) for row in check_matrix3(field, m).tolist())


# ---------------------------------------------------------------------------
# DP: PID with reference feed-forward, (2.14)-(2.18), (4.1)
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class DPGains:
    """Gains of the DP law (2.16) and the feed-forward model (2.17).

    ``Kp`` (N/m, N/m, N m/rad), ``Kd`` (N s/m, ..., N m s/rad), ``Ki``
    (N/(m s), ...) act on body-frame errors; ``M`` (kg, kg m^2) and ``D``
    (N s/m, ...) are the vessel model used by the feed-forward
    ``tau_ff = M nu_d' + D nu_d``. All 3x3, stored as tuples of tuples.
    """

    Kp: tuple
    Kd: tuple
    Ki: tuple
    M: tuple
    D: tuple

    def __post_init__(self):
        for name in ("Kp", "Kd", "Ki", "M", "D"):
            object.__setattr__(self, name, _matrix3(f"control.{name}", getattr(self, name)))
        # the five matrices row by row in one flat tuple, read by dp_terms' unrolled products
        object.__setattr__(self, "_flat", tuple(v for name in ("Kp", "Kd", "Ki", "M", "D")
                                                for row in getattr(self, name) for v in row))


def dp_gains(M, D, omega_n=DEFAULT_DP_OMEGA_N, zeta=DEFAULT_DP_ZETA, method="fossen"):
    """PID gains by pole placement on the linear model ``M nu' + D nu = tau``.

    ``method="fossen"`` (Fossen 2021, section 15; docs/references.md)::

        Kp = M W^2,  Kd = 2 Z W M - D,  Ki = (W / 10) Kp

    with ``W = diag(omega_n)``, ``Z = diag(zeta)`` (scalars broadcast). For a
    scalar ``omega_n``, ``zeta`` the closed loop of the linear model (body
    frame, small heading change) is exactly
    ``M (s^3 + 2 zeta w s^2 + w^2 s + w^3/10) = 0`` even with coupled M, D
    (each root three times). This is *not* the same as
    ``(s^2 + 2 zeta w s + w^2)(s + w/10)``: for w = 0.3 rad/s, zeta = 1 the
    roots are -0.384, -0.176, -0.040 rad/s (all real, no overshoot).

    ``method="exact"`` places the poles exactly at the roots of
    ``(s^2 + 2 zeta w s + w^2)(s + w/10)``::

        Kd = M (2 Z W + W/10) - D,  Kp = M W^2 (I + 2 Z / 10),  Ki = M W^3 / 10

    (exact for scalar omega_n/zeta; per-DOF values are exact when M and D are
    diagonal).

    Parameters
    ----------
    M, D : 3x3 array-like
        Mass (incl. added mass) and linear damping, SI.
    omega_n : float or 3 floats
        Closed-loop natural frequency per DOF (surge, sway, yaw), rad/s, > 0.
    zeta : float or 3 floats
        Closed-loop relative damping, > 0.
    method : {"fossen", "exact"}

    Returns
    -------
    DPGains
    """
    check_choice("control.method", method, ("fossen", "exact"))
    M = _matrix3("vessel.M", M)
    D = _matrix3("vessel.D", D)
    w = _broadcast3("control.omega_n", omega_n, check_positive, "rad/s")
    z = _broadcast3("control.zeta", zeta, check_positive, "")
    Kp, Kd, Ki = [], [], []
    for i in range(3):
        # row i of (M W^k): M[i][j] * w[j]^k (the gain multiplies error component j)
        if method == "fossen":
            kp = [M[i][j] * w[j] ** 2 for j in range(3)]
            kd = [2.0 * z[j] * w[j] * M[i][j] - D[i][j] for j in range(3)]
            ki = [w[j] / 10.0 * kp[j] for j in range(3)]
        else:
            kp = [M[i][j] * w[j] ** 2 * (1.0 + 2.0 * z[j] / 10.0) for j in range(3)]
            kd = [M[i][j] * (2.0 * z[j] * w[j] + w[j] / 10.0) - D[i][j] for j in range(3)]
            ki = [M[i][j] * w[j] ** 3 / 10.0 for j in range(3)]
        Kp.append(kp)
        Kd.append(kd)
        Ki.append(ki)
    return DPGains(Kp, Kd, Ki, M, D)


def _broadcast3(field, value, check, unit):
    return check_triple(field, value, check, unit=unit)


def integrator_derivative(eta, eta_d, dp_enabled):
    """Derivative of the PID integrator state z (NED) (2.16), frozen outside DP (4.1).

    Returns ``eta - eta_d`` (heading wrapped to [-pi, pi)) when ``dp_enabled``,
    else ``(0, 0, 0)``: the state is held, not reset, and resumes when DP returns.
    """
    if not dp_enabled:
        return (0.0, 0.0, 0.0)
    return (eta[0] - eta_d[0], eta[1] - eta_d[1], wrap_angle(eta[2] - eta_d[2]))


def dp_terms(gains, eta, nu, eta_d, eta_d_dot, eta_d_ddot, z, feedforward=True):
    """The DP PID term (2.16) and the reference feed-forward (2.17), body frame.

    ::

        eta~  = R(psi)^T (eta - eta_d)          heading wrapped     (2.14)
        nu_d  = R(psi)^T eta_d'                                     (2.15)
        nu~   = nu - nu_d
        nu_d' = R(psi)^T eta_d'' - S(r) R(psi)^T eta_d'
        tau_PID = -Kp eta~ - Kd nu~ - Ki R(psi)^T z                 (2.16), (4.1)
        tau_ff  = M nu_d' + D nu_d                                  (2.17)

    Rotation is by the measured heading psi (the thesis's (2.14) writes
    R^T(psi_d); they agree when the heading is tracked). The integral ``z`` is
    the NED error integral (:func:`integrator_derivative`), rotated with psi.
    ``S(r) = [[0, -r, 0], [r, 0, 0], [0, 0, 0]]`` with r = nu[2] the yaw rate.
    (:func:`dp_terms_flat` is the same on the measurement and the controller states as two
    flat sequences.)

    Parameters
    ----------
    gains : DPGains
    eta, nu : 3 floats
        Pose (NED: m, m, rad) and body velocity (m/s, m/s, rad/s).
    eta_d, eta_d_dot, eta_d_ddot : 3 floats
        Reference-model outputs (NED), see :mod:`docking.reference`.
    z : 3 floats
        Integrator state (NED).
    feedforward : bool
        If False, tau_ff is zero.

    Returns
    -------
    (tau_pid, tau_ff) : two tuples of 3 floats (N, N, N m), body frame
    """
    return dp_terms_flat(gains, (eta[0], eta[1], eta[2], nu[0], nu[1], nu[2]),
                         (eta_d[0], eta_d[1], eta_d[2], eta_d_dot[0], eta_d_dot[1], eta_d_dot[2],
                          eta_d_ddot[0], eta_d_ddot[1], eta_d_ddot[2], z[0], z[1], z[2]), feedforward)


def dp_terms_flat(gains, y, x, feedforward=True):
    """:func:`dp_terms` with ``y = (eta, nu, ...)`` and ``x = (eta_d, eta_d', eta_d'', z, ...)`` flat.

    ``y[0:6]`` is the pose and body velocity (the first six controller inputs), ``x[0:12]`` the
    reference-model states and the integrator (the first twelve controller states, see
    :mod:`docking.supervisor`); further entries are ignored. The controller's hot path: no
    slices of its state and input are built for it.
    """
    n, e, psi, u, v, r = y[0:6]
    nd, ed, pd, vn, ve, vdr, an, ae, adr, z0, z1, zr = x[0:12]
    c = math.cos(psi)
    s = math.sin(psi)
    en = n - nd
    ee = e - ed
    ep = wrap_angle(psi - pd)
    # body-frame position error (2.14)
    ex = c * en + s * ee
    ey = -s * en + c * ee
    # desired body velocity and velocity error (2.15)
    vdx = c * vn + s * ve
    vdy = -s * vn + c * ve
    nx = u - vdx
    ny = v - vdy
    nr = r - vdr
    # integral, rotated into the body frame
    zx = c * z0 + s * z1
    zy = -s * z0 + c * z1
    # the products Kp e~, Kd nu~, Ki R^T z, M nu_d', D nu_d written out (each row a[0] x0 + a[1] x1 +
    # a[2] x2, in that order: this is the closed loop's hottest function)
    (p0, p1, p2, p3, p4, p5, p6, p7, p8, d0, d1, d2, d3, d4, d5, d6, d7, d8,
     i0, i1, i2, i3, i4, i5, i6, i7, i8, m0, m1, m2, m3, m4, m5, m6, m7, m8,
     q0, q1, q2, q3, q4, q5, q6, q7, q8) = gains._flat
    tau_pid = (-(p0 * ex + p1 * ey + p2 * ep) - (d0 * nx + d1 * ny + d2 * nr) - (i0 * zx + i1 * zy + i2 * zr),
               -(p3 * ex + p4 * ey + p5 * ep) - (d3 * nx + d4 * ny + d5 * nr) - (i3 * zx + i4 * zy + i5 * zr),
               -(p6 * ex + p7 * ey + p8 * ep) - (d6 * nx + d7 * ny + d8 * nr) - (i6 * zx + i7 * zy + i8 * zr))
    if not feedforward:
        return tau_pid, (0.0, 0.0, 0.0)
    # nu_d' = R^T eta_d'' - S(r) R^T eta_d'
    adx = c * an + s * ae + r * vdy
    ady = -s * an + c * ae - r * vdx
    return tau_pid, ((m0 * adx + m1 * ady + m2 * adr) + (q0 * vdx + q1 * vdy + q2 * vdr),
                     (m3 * adx + m4 * ady + m5 * adr) + (q3 * vdx + q4 * vdy + q5 * vdr),
                     (m6 * adx + m7 * ady + m8 * adr) + (q6 * vdx + q7 * vdy + q8 * vdr))


def dp_control(gains, eta, nu, eta_d, eta_d_dot, eta_d_ddot, z, feedforward=True):
    """The DP law tau_DP = tau_PID + tau_ff (2.18), body frame (N, N, N m).

    Also the UNB1 law (4.7), run on the reset reference. See :func:`dp_terms`.
    """
    p, f = dp_terms(gains, eta, nu, eta_d, eta_d_dot, eta_d_ddot, z, feedforward)
    return (p[0] + f[0], p[1] + f[1], p[2] + f[2])


# ---------------------------------------------------------------------------
# walls and switching guards (section 4.4)
# ---------------------------------------------------------------------------

def prepare_walls(walls):
    """Normalise walls to a tuple of ``(N0, E0, cos beta, sin beta, beta)``.

    Accepts ``((N, E), beta)``, ``(N, E, beta)``, objects with ``.point`` and
    ``.beta``, or already prepared 5-tuples. Do it once, outside the solver's
    hot path; every function below that takes ``walls`` accepts either form.
    """
    out = []
    try:
        items = list(walls)
    except TypeError:
        raise ConfigError("quay.walls", f"must be a list of walls, got {walls!r}") from None
    if not items:
        raise ConfigError("quay.walls", "must contain at least one wall")
    for k, w in enumerate(items):
        if hasattr(w, "point") and hasattr(w, "beta"):
            (n0, e0), beta = w.point, w.beta
        elif len(w) == 5:
            n0, e0, _, _, beta = w
        elif len(w) == 3:
            n0, e0, beta = w
        elif len(w) == 2:
            (n0, e0), beta = w
        else:
            raise ConfigError(f"quay.walls[{k}]", f"must be ((N, E), beta), got {w!r}")
        try:
            n0, e0, beta = float(n0), float(e0), float(beta)
        except (TypeError, ValueError):
            raise ConfigError(f"quay.walls[{k}]", f"must be numbers, got {w!r}") from None
        if not all(math.isfinite(v) for v in (n0, e0, beta)):
            raise ConfigError(f"quay.walls[{k}]", f"must be finite, got {w!r}")
        out.append((n0, e0, math.cos(beta), math.sin(beta), beta))
    return _PreparedWalls(out)


class _PreparedWalls(tuple):
    """The tuple :func:`prepare_walls` returns: marked, so :func:`_walls` passes it on unchecked."""

    __slots__ = ()


def _walls(walls):
    # fast paths: made by prepare_walls, or already in its form
    if type(walls) is _PreparedWalls:
        return walls
    if isinstance(walls, tuple) and walls and isinstance(walls[0], tuple) and len(walls[0]) == 5:
        return walls
    return prepare_walls(walls)


def wall_distances(eta, walls):
    """Distance from the vessel position to each wall, ``-p_i`` (m); < 0 means penetration."""
    n, e = eta[0], eta[1]
    return tuple(-((n - w[0]) * w[2] + (e - w[1]) * w[3]) for w in _walls(walls))


def arrival_guard(eta, walls, berth_switch_distance):
    """Berthing switch sup 1 -> 2 (4.2, 4.4): within the distance of *every* wall.

    ``h = max_i (dist_i - d_b)``; ``h <= 0`` switches. Table 5.1: d_b = 0.5 m.
    """
    n, e = eta[0], eta[1]
    h = -math.inf
    for w in _walls(walls):
        d = -((n - w[0]) * w[2] + (e - w[1]) * w[3]) - berth_switch_distance
        if d > h:
            h = d
    return h


def sw1_guard(eta, walls, switch_distance):
    """SW1 hand-over (UNB2, sup 3 -> 4): *any* wall cleared by ``switch_distance``.

    ``h = min_i (d_sw - dist_i)``; ``h <= 0`` switches. Thesis: 0.5 m.
    """
    n, e = eta[0], eta[1]
    h = math.inf
    for w in _walls(walls):
        d = switch_distance + ((n - w[0]) * w[2] + (e - w[1]) * w[3])
        if d < h:
            h = d
    return h


def sw2_guard(eta, walls, switch_distance):
    """SW2 hand-over (UNB2, sup 3 -> 4): *all* walls cleared by ``switch_distance``.

    ``h = max_i (d_sw - dist_i)``; ``h <= 0`` switches.
    """
    n, e = eta[0], eta[1]
    h = -math.inf
    for w in _walls(walls):
        d = switch_distance + ((n - w[0]) * w[2] + (e - w[1]) * w[3])
        if d > h:
            h = d
    return h


def handover_guard(eta, walls, switch_distance, criterion="SW1"):
    """:func:`sw1_guard` or :func:`sw2_guard` by name ("SW1" | "SW2")."""
    check_choice("unberthing.switch", criterion, ("SW1", "SW2"))
    if criterion == "SW1":
        return sw1_guard(eta, walls, switch_distance)
    return sw2_guard(eta, walls, switch_distance)


def reset_target(eta, walls, reset_distance, heading=None):
    """Pose the reference model is reset to at unberthing (thesis section 4.3).

    The thesis switches to a secondary reference model settled at a set-point
    ``reset_distance`` from the quay in both x and y (Table 5.1: 0.5 m, 0.1 m);
    here: the position nearest to the current one that lies at distance
    ``reset_distance`` from every given wall (least-norm correction
    ``delta = N^T (N N^T)^+ (-d - p)``, N the wall normals, p the
    penetrations). For the thesis corner this is ``(3 - d, 5 - d)`` whatever
    the current position; for a single wall the along-wall coordinate is kept.
    Pass only the walls the vessel lies against. Parallel duplicate walls are
    handled by the pseudo-inverse. The abort's safe mode holds the target of the
    walls within its standoff (``docking.supervisor``, ``abort.standoff``).

    Parameters
    ----------
    eta : 3 floats
        Current pose (NED).
    walls : walls (see module doc)
    reset_distance : float
        m, >= 0.
    heading : float or None
        Heading of the target; None keeps the current heading ``eta[2]``.

    Returns
    -------
    (N, E, psi)
        Use with :func:`docking.reference.settled_state` for the jump map.
    """
    d = check_nonnegative("unberthing.reset_distance", reset_distance, "m")
    ws = _walls(walls)
    n, e = float(eta[0]), float(eta[1])
    # residuals: want n_i . (x - pt_i) = -d, i.e. p_i + n_i.delta = -d
    rows = [(w[2], w[3]) for w in ws]
    rhs = [-d - ((n - w[0]) * w[2] + (e - w[1]) * w[3]) for w in ws]
    Nm = np.array(rows)
    delta = np.linalg.pinv(Nm) @ np.array(rhs)
    psi = float(eta[2]) if heading is None else float(heading)
    return (n + float(delta[0]), e + float(delta[1]), psi)


# ---------------------------------------------------------------------------
# berthing and quayside (4.2)-(4.6)
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class BerthingParams:
    """Bias of the berthing force (4.3)-(4.4).

    Parameters
    ----------
    b_max : float or tuple of floats
        Maximum bias, N, >= 0: one for every wall, or one per wall. Thesis: 10 % of the
        maximum force of the vessel (section 4.2.2), 0.1 x 10 N = 1 N for Cybership 3; see
        :func:`thesis_bias`.
    ramp_time : float
        T of (4.4): the bias grows linearly from 0 to b_max over T seconds,
        > 0. Not given in the thesis; ours.
    """

    b_max: object = 1.0
    ramp_time: float = 10.0

    def __post_init__(self):
        b = self.b_max
        if isinstance(b, (tuple, list)):
            b = tuple(check_nonnegative(f"berthing.bias[{i}]", v, "N") for i, v in enumerate(b))
        else:
            b = check_nonnegative("berthing.bias", b, "N")
        object.__setattr__(self, "b_max", b)
        object.__setattr__(self, "ramp_time", check_positive("berthing.ramp_time", self.ramp_time, "s"))


def thesis_bias(tau_max, walls, psi, fraction=0.1):
    """The thesis's bias: ``fraction`` of the vessel's maximum force towards each wall (4.2.2).

    "In this thesis the bias in the berthing force is set to 10 % of the maximum force of the
    vessel." The thrusters saturate per body axis (``|X| <= X_max``, ``|Y| <= Y_max``, thesis
    5.1.1), so the largest force along the wall's normal at heading ``psi`` is
    ``min(X_max / |cos(beta - psi)|, Y_max / |sin(beta - psi)|)``; the bias is ``fraction`` of
    it: per axis, 0.1 x 10 N = 1 N for Cybership 3 at the thesis's berth, and it scales with the
    vessel (Froude: as a force, lambda^3).

    Parameters
    ----------
    tau_max : 3 floats
        N, N, N m.
    walls : walls (see module doc)
    psi : float
        Berth heading, rad.
    fraction : float

    Returns
    -------
    tuple of float
        N, one per wall.
    """
    out = []
    for w in _walls(walls):
        cx, cy = abs(math.cos(w[4] - psi)), abs(math.sin(w[4] - psi))
        cap = min(tau_max[0] / cx if cx > 1e-12 else math.inf, tau_max[1] / cy if cy > 1e-12 else math.inf)
        out.append(fraction * cap)
    return tuple(out)


def bias_ned(t_since_berthing, walls, params):
    """The berthing bias in NED, (4.4)-(4.6).

    ``b^N(t) = b_max min(t / T, 1)`` (t < 0 gives 0) along each wall's into-quay
    normal: ``f^N = b^N(t) sum_i (cos beta_i, sin beta_i)``, no yaw moment.
    In the body frame this is (4.5)-(4.6): ``b_x = b^N sum cos(beta_i - psi)``,
    ``b_y = b^N sum sin(beta_i - psi)``.
    """
    t = t_since_berthing
    if t <= 0.0:
        r = 0.0
    elif t >= params.ramp_time:
        r = 1.0
    else:
        r = t / params.ramp_time
    ws = _walls(walls)
    bm = params.b_max
    if not isinstance(bm, tuple):
        bm = (bm,) * len(ws)            # one bias for every wall
    fn = 0.0
    fe = 0.0
    for i, w in enumerate(ws):
        b = r * bm[i]
        fn += b * w[2]
        fe += b * w[3]
    return (fn, fe, 0.0)


def berthing_force_ned(t_since_berthing, tau_frozen_ned, walls, params):
    """Berthing force tau_b (4.3) in NED: frozen DP output + bias (4.4).

    ``tau_frozen_ned`` is the DP output at the berthing switch, converted with
    :func:`to_ned` at the heading of that instant (thesis A6/A10: held in NED).
    """
    b = bias_ned(t_since_berthing, walls, params)
    return (tau_frozen_ned[0] + b[0], tau_frozen_ned[1] + b[1], tau_frozen_ned[2])


def berthing_force(t_since_berthing, psi, tau_frozen_ned, walls, params, yaw_moment=None):
    """Commanded berthing/quayside force (4.3)-(4.6), body frame (N, N, N m).

    ``tau = R(psi)^T (tau_frozen^N + b^N(t) sum_i n_i)``. ``t_since_berthing`` is the bias
    clock: from arrival at the quay (thesis 4.2.2, the supervisor's default) or from the
    berthing switch (``berthing.bias_clock = "switch"``).

    Yaw: ``yaw_moment=None`` uses the frozen yaw moment (thesis literal, 4.3);
    pass a number (e.g. the DP yaw channel) to hold the heading instead — the
    quay model exerts no yaw moment, so a frozen non-zero moment turns the
    vessel at the quay.
    """
    f = berthing_force_ned(t_since_berthing, tau_frozen_ned, walls, params)
    body = to_body(f, psi)
    yaw = f[2] if yaw_moment is None else yaw_moment
    return (body[0], body[1], yaw)


# ---------------------------------------------------------------------------
# unberthing UNB2 (4.8)-(4.10)
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class WindFeedforwardParams:
    """Wind feed-forward of UNB2 (4.9)-(4.10) and the quality of its wind estimate.

    Parameters
    ----------
    enabled : bool
        Thesis scenarios: with and without.
    accuracy : float
        Scale of the estimated wind load relative to the true one, >= 0.
        1 = the true load, as in the thesis (5.1.4); < 1 under-reads.
    bias : 3 floats
        Constant additive error of the estimated load, NED (N, N, N m). A
        constant bias cancels in the difference (4.10); it matters only if it
        is applied to one of the two readings (see :func:`wind_load_estimate`).
    """

    enabled: bool = False
    accuracy: float = 1.0
    bias: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        if not isinstance(self.enabled, bool):
            raise ConfigError("unberthing.wind_feedforward", f"must be true or false, got {self.enabled!r}")
        object.__setattr__(
            self, "accuracy", check_nonnegative("unberthing.feedforward_accuracy", self.accuracy)
        )
        b = _broadcast3("unberthing.feedforward_bias", self.bias, check_finite, "N")
        object.__setattr__(self, "bias", b)


def wind_load_estimate(true_load_body, psi, params):
    """Estimated wind load in NED from the true body-frame load (the 'sensor').

    ``w_hat^N = accuracy * R(psi) tau_w + bias``.
    """
    f = to_ned(true_load_body, psi)
    a = params.accuracy
    b = params.bias
    return (a * f[0] + b[0], a * f[1] + b[1], a * f[2] + b[2])


def wind_feedforward_ned(w_unb_ned, w_berth_ned):
    """Wind feed-forward term of UNB2 in NED: ``-(tau_w,unb - tau_w,b)`` (4.9)-(4.10).

    Sign (thesis A11): tau_w is the wind load *on the vessel*; the change since
    berthing is *cancelled*, so wind grown towards the quay adds force away from
    it ("greater with wind from sea", section 4.5). The printed (4.9) has
    ``+ tau~_w``, which would do the opposite.
    """
    return (
        -(w_unb_ned[0] - w_berth_ned[0]),
        -(w_unb_ned[1] - w_berth_ned[1]),
        -(w_unb_ned[2] - w_berth_ned[2]),
    )


def unberthing_force(psi, tau_b_ned, feedforward_ned=(0.0, 0.0, 0.0), yaw_moment=None):
    """UNB2 unberthing force (4.8)-(4.9), body frame (N, N, N m).

    ``tau = R(psi)^T (-tau_b^N + ff^N)`` with ``tau_b^N`` the berthing force
    (4.3) in NED at departure (:func:`berthing_force_ned` at the departure time:
    frozen DP output + full bias) and ``ff^N`` from
    :func:`wind_feedforward_ned` (zero without feed-forward). Held
    perpendicular to the quay in NED while the vessel turns (thesis Fig. 5.14).

    Yaw: ``yaw_moment=None`` gives the literal reversed frozen yaw moment
    ``-tau_b[2] + ff[2]``; pass the DP yaw channel to keep heading control
    during UNB2 (the thesis's vessel turns during UNB2), ``ff[2]`` is added.
    """
    fn = -tau_b_ned[0] + feedforward_ned[0]
    fe = -tau_b_ned[1] + feedforward_ned[1]
    c = math.cos(psi)
    s = math.sin(psi)
    yaw = (-tau_b_ned[2] if yaw_moment is None else yaw_moment) + feedforward_ned[2]
    return (c * fn + s * fe, -s * fn + c * fe, yaw)
