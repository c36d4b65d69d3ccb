"""The 3-DOF surface-vessel model (surge, sway, yaw) and its parameter presets.

Model
-----
Kinematics and kinetics, thesis (2.5)-(2.6) with the optional terms of (2.4)::

    eta' = R(psi) nu                                  (2.5)
    M nu' + C(nu) nu + D(nu) nu = tau_total           (2.6), C and D(nu) as in (2.4)

with ``eta = (N, E, psi)`` in NED [m, m, rad], ``nu = (u, v, r)`` in the body
frame [m/s, m/s, rad/s] and ``tau_total = (X, Y, N)`` [N, N, N m] the sum of
thrust, environment and contact forces. ``R(psi)`` is (2.2).

* ``D(nu) = D_L + D_NL(nu)``: ``D_L`` is the linear damping matrix; ``D_NL``
  the optional quadratic/cubic terms of Skjetne, Smogeli & Fossen (2004)
  (:class:`NonlinearDamping`).
* ``C(nu)`` (when ``coriolis=True``) is the rigid-body plus added-mass
  Coriolis-centripetal matrix. For a 3-DOF model whose mass matrix has the
  structure ``[[m11, 0, 0], [0, m22, m23], [0, m32, m33]]`` the usual forms
  (Fossen 2011, eqs. (6.43) and (7.17), ``C_A`` for ``M_A`` and ``C_RB`` for
  ``M_RB = [[m, 0, 0], [0, m, m x_g], [0, m x_g, I_z]]``) are linear in the
  entries of their mass matrix, so their sum depends on ``M = M_RB + M_A``
  only::

      C(nu) = [[0, 0, -m22 v - m_23 r], [0, 0, m11 u], [m22 v + m_23 r, -m11 u, 0]],
      m_23 = (m23 + m32) / 2.

  It is skew-symmetric, so it does no work: ``nu . C(nu) nu = 0``. There is no
  current, so ``nu_r = nu``.

The thesis uses the low-speed model without ``C`` and with linear ``D``
(2.6); that is the default for the ``cs3`` and ``psv`` presets.

Presets
-------
``cs3``
    Cybership 3, the thesis's 1:30 PSV model (appendix B, table B.1 / B.2):
    m = 86.5 kg, L_pp = 1.971 m, L_oa = 2.275 m, B = 0.437 m, T = 0.153 m,
    I_z = 18.939 kg m^2. Its hydrodynamic matrices are unpublished; as a proxy
    we take Fossen's linear DP model of a supply vessel in bis units (Fossen,
    Sagatun & Sorensen 1996, Control Eng. Practice 4(3):369-376; MSS
    ``supply.m``) and make it dimensional with CS3's mass and L = L_pp.

    **The bis scaling, checked.** The bis system takes mass unit m, length unit
    L and time unit sqrt(L/g). Hence velocity unit sqrt(gL), angular velocity
    sqrt(g/L), acceleration g, angular acceleration g/L, force mg, moment mgL.
    An entry of M maps an acceleration to a force, so

    - M11, M22 [kg]       : mg / g            = m
    - M23 [kg m]          : mg / (g/L)        = m L      (force / angular acceleration)
    - M32 [kg m]          : mgL / g           = m L      (moment / acceleration)
    - M33 [kg m^2]        : mgL / (g/L)       = m L^2

    i.e. ``M = m T^-1 M'' T^-1`` with ``T^-1 = diag(1, 1, L)``; an entry of D maps
    a velocity to a force, so

    - D11, D22 [kg/s]     : mg / sqrt(gL)     = m sqrt(g/L)
    - D23 [kg m/s]        : mg / sqrt(g/L)    = m sqrt(g/L) L
    - D32 [kg m/s]        : mgL / sqrt(gL)    = m sqrt(g/L) L
    - D33 [kg m^2/s]      : mgL / sqrt(g/L)   = m sqrt(g/L) L^2

    i.e. ``D = m sqrt(g/L) T^-1 D'' T^-1``. With g = 9.81 m/s^2 this gives
    M = [[97.52, 0, 0], [0, 163.50, -12.68], [0, -12.68, 42.95]] and
    D = [[6.909, 0, 0], [0, 22.83, -4.717], [0, -1.560, 23.09]] (the test
    suite checks these digits; D23 is exactly -4.71645, which the printed
    -4.717 gets by rounding m sqrt(g/L) = 192.98 to 193.0 first). Note M33 = 42.95 kg m^2 is the bis model's
    rigid-body plus added inertia; it is not derived from CS3's I_z, which is
    kept in the parameters for reference only.
``cybership2``
    Cybership II (1:70 supply ship), Skjetne, Smogeli & Fossen (2004), Modeling,
    Identification and Control 25(1):3-27, with its nonlinear damping and
    Coriolis terms.
``psv``
    ``cs3`` Froude-scaled to full size with lambda = 30 (:func:`froude_scale`).
    Its mass is 86.5 * 30^3 = 2 335 500 kg; the thesis's full-scale column
    (2 067 300 kg) instead scales the 1988 model mass 74.7 kg with lambda^3 and
    the sea/fresh water density ratio 1.025.

Froude scaling
--------------
Geometric scale lambda, same g: lengths x lambda, times and velocities x
sqrt(lambda), accelerations x 1, angular velocities x 1/sqrt(lambda), angular
accelerations x 1/lambda, mass x rho_ratio lambda^3, forces x rho_ratio lambda^3,
moments x rho_ratio lambda^4. A coefficient that maps a product of motion
components to a load component scales as (scale of the load) / (product of the
scales of the motion components); see :func:`froude_scale` for the table.
"""

from __future__ import annotations

import dataclasses
import math
import types
from typing import Mapping, Optional

import numpy as np

from .errors import ConfigError, check_matrix3, check_positive

__all__ = [
    "G",
    "VesselParams",
    "NonlinearDamping",
    "VesselDynamics",
    "rotation",
    "coriolis_matrix",
    "damping_matrix",
    "vessel_derivative",
    "froude_scale",
    "preset",
    "PRESETS",
    "outline",
    "SUPPLY_BIS_M",
    "SUPPLY_BIS_D",
]

#: Acceleration of gravity [m/s^2]; the value that reproduces the bis scaling's printed digits.
from .kinematics import G  # noqa: E402  (standard gravity, one owner: docking.kinematics)

#: Fossen, Sagatun & Sorensen (1996) supply vessel, bis (non-dimensional) mass matrix M'' (MSS supply.m).
SUPPLY_BIS_M = ((1.1274, 0.0, 0.0), (0.0, 1.8902, -0.0744), (0.0, -0.0744, 0.1278))
#: Same source, bis linear damping matrix D''.
SUPPLY_BIS_D = ((0.0358, 0.0, 0.0), (0.0, 0.1183, -0.0124), (0.0, -0.0041, 0.0308))


# ------------------------------------------------------------------------------------------
# parameters
# ------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class NonlinearDamping:
    """Nonlinear hydrodynamic damping derivatives (SNAME notation, dissipative ones < 0).

    ``D_NL(nu)`` (Skjetne, Smogeli & Fossen 2004, eq. for D(nu))::

        d11 = -X_uu |u| - X_uuu u^2
        d22 = -Y_vv |v| - Y_rv |r|        d23 = -Y_vr |v| - Y_rr |r|
        d32 = -N_vv |v| - N_rv |r|        d33 = -N_vr |v| - N_rr |r|

    Units (coefficient maps the motion product to the load): X_uu, Y_vv
    [kg/m]; X_uuu [kg s/m^2]; Y_rv, Y_vr, N_vv [kg]; Y_rr, N_rv, N_vr [kg m];
    N_rr [kg m^2]. Here ``X_uu`` is X_{|u|u}, ``Y_rv`` is Y_{|r|v}, etc.
    """

    X_uu: float = 0.0
    X_uuu: float = 0.0
    Y_vv: float = 0.0
    Y_rv: float = 0.0
    Y_vr: float = 0.0
    Y_rr: float = 0.0
    N_vv: float = 0.0
    N_rv: float = 0.0
    N_vr: float = 0.0
    N_rr: float = 0.0

    # (field, load index, motion indices) for Froude scaling; u=0, v=1, r=2, load X=0, Y=1, N=2
    _DIMS = (("X_uu", 0, (0, 0)), ("X_uuu", 0, (0, 0, 0)), ("Y_vv", 1, (1, 1)), ("Y_rv", 1, (2, 1)),
             ("Y_vr", 1, (1, 2)), ("Y_rr", 1, (2, 2)), ("N_vv", 2, (1, 1)), ("N_rv", 2, (2, 1)),
             ("N_vr", 2, (1, 2)), ("N_rr", 2, (2, 2)))

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ConfigError(f"vessel.damping_nl.{f.name}", f"must be a finite number, got {v!r}")
            object.__setattr__(self, f.name, float(v))
        for name in ("X_uu", "X_uuu", "Y_vv", "N_rr"):
            if getattr(self, name) > 0:
                raise ConfigError(f"vessel.damping_nl.{name}",
                                  f"must be <= 0 (dissipative, SNAME sign), got {getattr(self, name)!r}")


def _matrix(field, value):
    return check_matrix3(field, value)


@dataclasses.dataclass(frozen=True, eq=False)
class VesselParams:
    """Parameters of the 3-DOF vessel model, validated at construction.

    Parameters
    ----------
    name : str
    mass : float
        Rigid-body mass m [kg].
    L_pp : float
        Length between perpendiculars [m] (the Froude reference length).
    L_oa : float
        Length over all [m], >= L_pp (used for the outline).
    beam : float
        Breadth B [m].
    draught : float
        Draught T [m].
    I_z : float
        Rigid-body yaw moment of inertia about the reference point [kg m^2]
        (informative; M carries the inertia the model uses).
    M : array_like, (3, 3)
        Mass matrix incl. added mass [kg, kg m; kg m, kg m^2]; symmetric part
        positive definite.
    D : array_like, (3, 3)
        Linear damping matrix [kg/s, kg m/s; kg m/s, kg m^2/s]; diagonal >= 0.
        (``D + D^T`` need not be definite: Cybership II's linear part is not,
        its nonlinear terms make the total dissipative at speed.)
    x_g : float
        Longitudinal centre of gravity from the reference point [m].
    damping_nl : NonlinearDamping, optional
        Quadratic/cubic damping; None for a linear model.
    coriolis : bool
        Include C(nu) nu.
    sources : mapping of str to str
        Where each number comes from.
    """

    name: str
    mass: float
    L_pp: float
    L_oa: float
    beam: float
    draught: float
    I_z: float
    M: np.ndarray
    D: np.ndarray
    x_g: float = 0.0
    damping_nl: Optional[NonlinearDamping] = None
    coriolis: bool = False
    sources: Mapping[str, str] = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError("vessel.name", f"must be a non-empty string, got {self.name!r}")
        set_("mass", check_positive("vessel.mass", self.mass, "kg"))
        for k in ("L_pp", "L_oa", "beam", "draught"):
            set_(k, check_positive(f"vessel.{k}", getattr(self, k), "m"))
        if self.L_oa < self.L_pp:
            raise ConfigError("vessel.L_oa", f"must be >= L_pp = {self.L_pp} m, got {self.L_oa!r}")
        set_("I_z", check_positive("vessel.I_z", self.I_z, "kg m^2"))
        x_g = self.x_g
        if isinstance(x_g, bool) or not isinstance(x_g, (int, float)) or not math.isfinite(x_g) \
                or abs(x_g) > self.L_oa / 2:
            raise ConfigError("vessel.x_g", f"must be a number in [-L_oa/2, L_oa/2] = "
                              f"[{-self.L_oa / 2}, {self.L_oa / 2}] m, got {x_g!r}")
        set_("x_g", float(x_g))
        M = _matrix("vessel.M", self.M)
        if M[0, 1] != 0 or M[0, 2] != 0 or M[1, 0] != 0 or M[2, 0] != 0:
            raise ConfigError("vessel.M", "must have zero surge-sway/yaw coupling (M12 = M13 = M21 = M31 = 0)")
        if np.min(np.linalg.eigvalsh(0.5 * (M + M.T))) <= 0:
            raise ConfigError("vessel.M", "must have a positive definite symmetric part")
        D = _matrix("vessel.D", self.D)
        if D[0, 1] != 0 or D[0, 2] != 0 or D[1, 0] != 0 or D[2, 0] != 0:
            raise ConfigError("vessel.D", "must have zero surge-sway/yaw coupling (D12 = D13 = D21 = D31 = 0)")
        if min(D[0, 0], D[1, 1], D[2, 2]) < 0:
            raise ConfigError("vessel.D", f"diagonal must be >= 0 (damping), got {np.diag(D).tolist()}")
        set_("M", M)
        set_("D", D)
        if self.damping_nl is not None and not isinstance(self.damping_nl, NonlinearDamping):
            raise ConfigError("vessel.damping_nl", f"must be a NonlinearDamping or None, got {self.damping_nl!r}")
        if not isinstance(self.coriolis, bool):
            raise ConfigError("vessel.coriolis", f"must be true or false, got {self.coriolis!r}")
        set_("sources", types.MappingProxyType(dict(self.sources)))

    def __eq__(self, other):
        if not isinstance(other, VesselParams):
            return NotImplemented
        for f in dataclasses.fields(self):
            a, b = getattr(self, f.name), getattr(other, f.name)
            if isinstance(a, np.ndarray):
                if not np.array_equal(a, b):
                    return False
            elif a != b:
                return False
        return True

    __hash__ = None

    def replace(self, **changes):
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    @property
    def M_inv(self):
        """Inverse of the mass matrix (3, 3)."""
        return np.linalg.inv(self.M)


# ------------------------------------------------------------------------------------------
# reference (numpy) model
# ------------------------------------------------------------------------------------------

from .kinematics import rotation  # noqa: E402,F401  (R(psi), thesis 2.2; one owner: docking.kinematics)


def coriolis_matrix(params, nu):
    """C(nu) = C_RB(nu) + C_A(nu) [kg/s ...] for the 3-DOF model (see module docstring)."""
    u, v, r = (float(a) for a in nu)
    M = params.M
    a = M[1, 1] * v + 0.5 * (M[1, 2] + M[2, 1]) * r
    b = M[0, 0] * u
    return np.array([[0.0, 0.0, -a], [0.0, 0.0, b], [a, -b, 0.0]])


def damping_matrix(params, nu):
    """D(nu) = D_L + D_NL(nu), (3, 3), units of D."""
    D = np.array(params.D, dtype=float)
    nl = params.damping_nl
    if nl is not None:
        u, v, r = (abs(float(a)) for a in nu)
        D[0, 0] += -nl.X_uu * u - nl.X_uuu * u * u
        D[1, 1] += -nl.Y_vv * v - nl.Y_rv * r
        D[1, 2] += -nl.Y_vr * v - nl.Y_rr * r
        D[2, 1] += -nl.N_vv * v - nl.N_rv * r
        D[2, 2] += -nl.N_vr * v - nl.N_rr * r
    return D


def vessel_derivative(params, eta, nu, tau_total):
    """Right-hand side of (2.5)-(2.6) (reference implementation, numpy).

    Parameters
    ----------
    params : VesselParams
    eta : array_like (3,)
        (N [m], E [m], psi [rad]).
    nu : array_like (3,)
        (u [m/s], v [m/s], r [rad/s]).
    tau_total : array_like (3,)
        (X [N], Y [N], N [N m]), all loads in the body frame.

    Returns
    -------
    eta_dot, nu_dot : ndarray (3,), ndarray (3,)
    """
    eta = np.asarray(eta, dtype=float)
    nu = np.asarray(nu, dtype=float)
    rhs = np.asarray(tau_total, dtype=float) - damping_matrix(params, nu) @ nu
    if params.coriolis:
        rhs = rhs - coriolis_matrix(params, nu) @ nu
    return rotation(eta[2]) @ nu, np.linalg.solve(params.M, rhs)


# ------------------------------------------------------------------------------------------
# fast model for the ODE right-hand side
# ------------------------------------------------------------------------------------------

class VesselDynamics:
    """Precomputed floats for the hot path: the same model as :func:`vessel_derivative`.

    All methods take and return plain floats/tuples (no numpy per call).

    Parameters
    ----------
    params : VesselParams
    """

    __slots__ = ("params", "m11", "m22", "m23s", "i11", "i22", "i23", "i32", "i33",
                 "d11", "d22", "d23", "d32", "d33", "nl", "coriolis", "_nlc")

    def __init__(self, params):
        if not isinstance(params, VesselParams):
            raise TypeError(f"params must be a VesselParams, got {type(params).__name__}")
        self.params = params
        M, D = params.M, params.D
        Mi = np.linalg.inv(M)
        self.m11 = float(M[0, 0])
        self.m22 = float(M[1, 1])
        self.m23s = 0.5 * float(M[1, 2] + M[2, 1])
        self.i11 = float(Mi[0, 0])
        self.i22, self.i23 = float(Mi[1, 1]), float(Mi[1, 2])
        self.i32, self.i33 = float(Mi[2, 1]), float(Mi[2, 2])
        self.d11 = float(D[0, 0])
        self.d22, self.d23 = float(D[1, 1]), float(D[1, 2])
        self.d32, self.d33 = float(D[2, 1]), float(D[2, 2])
        nl = params.damping_nl
        self.nl = nl is not None
        self._nlc = tuple(getattr(nl, f) for f, _, _ in NonlinearDamping._DIMS) if nl else (0.0,) * 10
        self.coriolis = bool(params.coriolis)

    def hydro(self, u, v, r):
        """(C(nu) + D(nu)) nu as a tuple (X, Y, N) [N, N, N m]."""
        fx = self.d11 * u
        fy = self.d22 * v + self.d23 * r
        fn = self.d32 * v + self.d33 * r
        if self.nl:
            Xuu, Xuuu, Yvv, Yrv, Yvr, Yrr, Nvv, Nrv, Nvr, Nrr = self._nlc
            au, av, ar = abs(u), abs(v), abs(r)
            fx -= (Xuu * au + Xuuu * u * u) * u
            fy -= (Yvv * av + Yrv * ar) * v + (Yvr * av + Yrr * ar) * r
            fn -= (Nvv * av + Nrv * ar) * v + (Nvr * av + Nrr * ar) * r
        if self.coriolis:
            a = self.m22 * v + self.m23s * r
            b = self.m11 * u
            fx -= a * r
            fy += b * r
            fn += a * u - b * v
        return fx, fy, fn

    def minv(self, X, Y, N):
        """M^-1 (X, Y, N) as a tuple [m/s^2, m/s^2, rad/s^2]."""
        return self.i11 * X, self.i22 * Y + self.i23 * N, self.i32 * Y + self.i33 * N

    def accel(self, u, v, r, X, Y, N):
        """nu' = M^-1 (tau - C(nu) nu - D(nu) nu) as a tuple."""
        hx, hy, hn = self.hydro(u, v, r)
        X -= hx
        Y -= hy
        N -= hn
        return self.i11 * X, self.i22 * Y + self.i23 * N, self.i32 * Y + self.i33 * N

    def derivative(self, psi, u, v, r, X, Y, N):
        """(N', E', psi', u', v', r') for heading psi, velocity (u, v, r) and total load (X, Y, N)."""
        c, s = math.cos(psi), math.sin(psi)
        hx, hy, hn = self.hydro(u, v, r)
        X -= hx
        Y -= hy
        N -= hn
        return (c * u - s * v, s * u + c * v, r,
                self.i11 * X, self.i22 * Y + self.i23 * N, self.i32 * Y + self.i33 * N)


# ------------------------------------------------------------------------------------------
# Froude scaling
# ------------------------------------------------------------------------------------------

def froude_scale(params, lam, rho_ratio=1.0, name=None):
    """Froude-scale a vessel by the geometric factor ``lam`` (same g).

    Scales, with ``k = rho_ratio``:

    ====================  ==================================  =====================
    quantity              dimension                           factor
    ====================  ==================================  =====================
    L_pp, L_oa, B, T, x_g length                              lam
    mass                  mass                                k lam^3
    I_z                   mass length^2                       k lam^5
    M11, M22              force / acceleration                k lam^3
    M23, M32              force/ang.acc, moment/acc           k lam^4
    M33                   moment / angular acceleration       k lam^5
    D11, D22              force / velocity                    k lam^2.5
    D23, D32              force/ang.vel, moment/vel           k lam^3.5
    D33                   moment / angular velocity           k lam^4.5
    X_uu, Y_vv            force / velocity^2                  k lam^2
    X_uuu                 force / velocity^3                  k lam^1.5
    Y_rv, Y_vr, N_vv      force/(ang.vel vel), moment/vel^2   k lam^3
    Y_rr, N_rv, N_vr      force/ang.vel^2, moment/(ang.vel v) k lam^4
    N_rr                  moment / angular velocity^2         k lam^5
    ====================  ==================================  =====================

    derived from load scales (k lam^3, k lam^3, k lam^4) for (X, Y, N), velocity
    scales (lam^0.5, lam^0.5, lam^-0.5) for (u, v, r) and acceleration scales
    (1, 1, lam^-1). A coefficient scales as load / product of motion scales.

    Parameters
    ----------
    params : VesselParams
    lam : float
        Geometric scale factor (> 0; 30 takes CS3 to full scale).
    rho_ratio : float
        Water density ratio target/source (1.025 for fresh-water model to sea).
    name : str, optional

    Returns
    -------
    VesselParams
    """
    lam = check_positive("scale", lam)
    k = check_positive("scale.rho_ratio", rho_ratio)
    load = np.array([k * lam ** 3, k * lam ** 3, k * lam ** 4])
    vel = np.array([lam ** 0.5, lam ** 0.5, lam ** -0.5])
    acc = np.array([1.0, 1.0, 1.0 / lam])
    M = params.M * load[:, None] / acc[None, :]
    D = params.D * load[:, None] / vel[None, :]
    nl = params.damping_nl
    if nl is not None:
        nl = NonlinearDamping(**{f: getattr(nl, f) * load[i] / float(np.prod(vel[list(idx)]))
                                 for f, i, idx in NonlinearDamping._DIMS})
    src = dict(params.sources)
    src["scaling"] = f"Froude-scaled from {params.name!r} with lambda = {lam:g}, rho ratio {k:g}"
    return VesselParams(
        name=name or f"{params.name}_x{lam:g}",
        mass=params.mass * k * lam ** 3, L_pp=params.L_pp * lam, L_oa=params.L_oa * lam,
        beam=params.beam * lam, draught=params.draught * lam, I_z=params.I_z * k * lam ** 5,
        M=M, D=D, x_g=params.x_g * lam, damping_nl=nl, coriolis=params.coriolis, sources=src)


# ------------------------------------------------------------------------------------------
# presets
# ------------------------------------------------------------------------------------------

def _bis_to_dimensional(m, L, Mbis, Dbis, g=G):
    """M = m T^-1 M'' T^-1, D = m sqrt(g/L) T^-1 D'' T^-1, T^-1 = diag(1, 1, L) (see module docstring)."""
    Ti = np.diag([1.0, 1.0, L])
    return m * Ti @ np.array(Mbis) @ Ti, m * math.sqrt(g / L) * Ti @ np.array(Dbis) @ Ti


def _cs3():
    m, Lpp = 86.5, 1.971
    M, D = _bis_to_dimensional(m, Lpp, SUPPLY_BIS_M, SUPPLY_BIS_D)
    return VesselParams(
        name="cs3", mass=m, L_pp=Lpp, L_oa=2.275, beam=0.437, draught=0.153, I_z=18.939,
        M=M, D=D, x_g=0.0,
        sources={
            "mass, L_pp, L_oa, beam, draught, I_z": "Steinsvik (2019) appendix B, tables B.1-B.2 "
                                                   "(Brodtkorb 2017), 2015 mass distribution",
            "M, D": "proxy: Fossen, Sagatun & Sorensen (1996) supply vessel in bis units (MSS supply.m), "
                    "M = m T^-1 M'' T^-1, D = m sqrt(g/L) T^-1 D'' T^-1, L = L_pp, g = 9.81",
            "x_g": "assumed 0: the reference point is taken at the CoG, as in the thesis (5.1.4)",
            "coriolis, damping_nl": "thesis (2.6): low-speed model, no Coriolis, linear damping",
        })


def _cybership2():
    m, xg, Iz = 23.8, 0.046, 1.760
    Xud, Yvd, Yrd, Nvd, Nrd = -2.0, -10.0, 0.0, 0.0, -1.0
    M = [[m - Xud, 0.0, 0.0], [0.0, m - Yvd, m * xg - Yrd], [0.0, m * xg - Nvd, Iz - Nrd]]
    Xu, Yv, Yr, Nv, Nr = -0.72253, -0.88965, -7.250, 0.03130, -1.900
    D = [[-Xu, 0.0, 0.0], [0.0, -Yv, -Yr], [0.0, -Nv, -Nr]]
    nl = NonlinearDamping(X_uu=-1.32742, X_uuu=-5.86643, Y_vv=-36.47287, Y_rv=-0.805, Y_vr=-0.845,
                          Y_rr=-3.450, N_vv=3.95645, N_rv=0.130, N_vr=0.080, N_rr=-0.750)
    return VesselParams(
        name="cybership2", mass=m, L_pp=1.255, L_oa=1.255, beam=0.29, draught=0.08, I_z=Iz,
        M=M, D=D, x_g=xg, damping_nl=nl, coriolis=True,
        sources={
            "mass, L_pp, beam, I_z, x_g, M, D, damping_nl": "Skjetne, Smogeli & Fossen (2004), "
                                                           "MIC 25(1):3-27",
            "L_oa": "assumed = L (only L is published)",
            "draught": "assumed 0.08 m (not in the source; used for nothing in the 3-DOF model)",
            "coriolis": "Skjetne et al. (2004) include C_RB + C_A",
        })


def _psv():
    p = froude_scale(_cs3(), 30.0, name="psv")
    src = dict(p.sources)
    src["all"] = "cs3 Froude-scaled with lambda = 30 (thesis: CS3 is a 1:30 model of a PSV)"
    return p.replace(sources=src)


PRESETS = {"cs3": _cs3, "cybership2": _cybership2, "psv": _psv}

def preset(name):
    """The parameters of a named vessel: ``"cs3"``, ``"cybership2"``, ``"psv"`` (see the module
    docstring) or any preset registered in ``docking.registry.VESSELS`` (:mod:`docking.presets`)."""
    if name in PRESETS:
        return PRESETS[name]()
    from . import registry
    return registry.VESSELS.get(name).vessel()


# ------------------------------------------------------------------------------------------
# outline
# ------------------------------------------------------------------------------------------

def outline(params, x_ref=0.0):
    """Hull outline polygon in the body frame, for plots.

    A transom stern, a parallel mid-body and a pointed bow over the last 30 % of
    L_oa (shape assumed, for drawing only). The reference point sits at
    ``x_ref`` from the middle of L_oa (default 0, assumed: the thesis places the
    reference at the CoG and LCG is near midship).

    Returns
    -------
    ndarray (K, 2)
        Closed polygon (first point repeated last) of (x forward, y starboard) [m].
    """
    L, B = params.L_oa, params.beam
    xs = -L / 2 - x_ref
    xb = L / 2 - x_ref
    xp = xb - 0.3 * L
    pts = [(xs, -0.45 * B), (xs, 0.45 * B), (xs + 0.05 * L, B / 2), (xp, B / 2)]
    for k in range(1, 8):  # elliptic bow quadrant, starboard then port
        a = k * math.pi / 16
        pts.append((xp + (xb - xp) * math.sin(a), B / 2 * math.cos(a)))
    pts.append((xb, 0.0))
    pts += [(x, -y) for x, y in reversed(pts[3:-1])]
    pts.append((xs + 0.05 * L, -B / 2))
    pts.append(pts[0])
    return np.array(pts)
