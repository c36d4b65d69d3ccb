"""Third-order reference model (thesis eq. 2.19; Fossen 2021, eq. 12.10).

Per degree of freedom i in {N, E, psi} (NED components; the thesis calls them
"surge, sway, yaw") the desired pose follows the set-point ``r_i`` through

    h(s) = eta_di / r_i = w^3 / ((s + w)(s^2 + 2 zeta w s + w^2))          (2.19)

realised as the state-space model (Fossen 2021, eq. 12.10)

    eta_d''' = w^3 (r - eta_d) - (2 zeta + 1) w^2 eta_d' - (2 zeta + 1) w eta_d''

(the denominator s^3 + (2z+1) w s^2 + (2z+1) w^2 s + w^3 equals
(s + w)(s^2 + 2 z w s + w^2)).

State layout (9 states, this order everywhere in the project)::

    x[0:3] = eta_d        = (N_d, E_d, psi_d)        m, m, rad   (NED)
    x[3:6] = eta_d_dot    = (N_d', E_d', psi_d')     m/s, m/s, rad/s
    x[6:9] = eta_d_ddot   = (N_d'', E_d'', psi_d'')  m/s^2, m/s^2, rad/s^2

Heading: the error ``r_psi - psi_d`` is taken on the shortest angle, wrapped
to [-pi, pi), so a set-point of 10 deg seen from psi_d = 350 deg is +20 deg
away; ``psi_d`` itself is not wrapped (it runs on continuously, 350 -> 370 deg).

Optional saturation (Fossen's reference-model block diagram with saturating
elements on velocity and acceleration): with limits ``v_max``, ``a_max`` the
velocity and acceleration used by the model are ``sat(eta_d')`` and
``sat(eta_d'')`` and an integrator that sits at its limit and is driven
further out is stopped (conditional integration, so the states cannot wind up
beyond the limits; they stay within them up to the ODE solver's step error).

The hot path (:func:`reference_rhs`, :func:`reference_derivative`) works on plain floats with
``math``; it costs about a microsecond without limits.

Default tuning for Cybership 3 (our proposal; the thesis gives none), see
``docs/thesis-notes.md`` section 7: ``omega_n = (0.04, 0.04, 0.08)`` rad/s,
``zeta = (1, 1, 1)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from docking.errors import check_positive, check_range, check_triple
from docking.kinematics import wrap_angle  # noqa: F401  (re-exported; docking.kinematics owns it)

__all__ = [
    "DEFAULT_OMEGA_N",
    "DEFAULT_ZETA",
    "ReferenceParams",
    "reference_derivative",
    "reference_rhs",
    "settled_state",
    "wrap_angle",
    "STATE_NAMES",
]

#: Cybership 3 proposal (rad/s), per DOF (N, E, psi); see docs/thesis-notes.md section 7.
DEFAULT_OMEGA_N = (0.04, 0.04, 0.08)
#: Critically damped: no overshoot of the set-point (the quay) by the reference.
DEFAULT_ZETA = (1.0, 1.0, 1.0)

#: Names of the 9 states, in layout order.
STATE_NAMES = (
    "N_d", "E_d", "psi_d",
    "N_d_dot", "E_d_dot", "psi_d_dot",
    "N_d_ddot", "E_d_ddot", "psi_d_ddot",
)



def _triple(field_name, value, check, **kw):
    """Broadcast a scalar to 3 DOFs and check each entry."""
    return check_triple(field_name, value, check, dofs="N, E, psi", **kw)


@dataclass(frozen=True)
class ReferenceParams:
    """Parameters of the third-order reference model (2.19), validated once.

    Parameters
    ----------
    omega_n : float or 3 floats
        Natural frequency per DOF (N, E, psi), rad/s, > 0.
    zeta : float or 3 floats
        Relative damping per DOF, in (0, 10].
    v_max : None, float or 3 floats
        Velocity limits (m/s, m/s, rad/s), > 0; None for no limit.
    a_max : None, float or 3 floats
        Acceleration limits (m/s^2, m/s^2, rad/s^2), > 0; None for no limit.

    Raises
    ------
    ConfigError
        Naming the field, e.g. ``reference.omega_n[1]: must be > 0 rad/s, got -1``.
    """

    omega_n: tuple = DEFAULT_OMEGA_N
    zeta: tuple = DEFAULT_ZETA
    v_max: tuple | None = None
    a_max: tuple | None = None
    _coef: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        w = _triple("reference.omega_n", self.omega_n, check_positive, unit="rad/s")
        z = _triple("reference.zeta", self.zeta, _check_zeta)
        vm = None if self.v_max is None else _triple("reference.v_max", self.v_max, check_positive)
        am = None if self.a_max is None else _triple("reference.a_max", self.a_max, check_positive)
        object.__setattr__(self, "omega_n", w)
        object.__setattr__(self, "zeta", z)
        object.__setattr__(self, "v_max", vm)
        object.__setattr__(self, "a_max", am)
        # (w^3, (2z+1) w^2, (2z+1) w) per DOF, flattened for the hot path
        coef = []
        for wi, zi in zip(w, z):
            k = 2.0 * zi + 1.0
            coef.extend((wi ** 3, k * wi * wi, k * wi))
        object.__setattr__(self, "_coef", tuple(coef))


def _check_zeta(name, value):
    v = check_positive(name, value)
    return check_range(name, v, 0.0, 10.0)


def _sat(x, lim):
    if x > lim:
        return lim
    if x < -lim:
        return -lim
    return x


def reference_derivative(params, r, eta_d, eta_d_dot, eta_d_ddot):
    """Time derivative of the 9 reference-model states (2.19 / Fossen eq. 12.10).

    Parameters
    ----------
    params : ReferenceParams
    r : 3 floats
        Set-point (N, E, psi) in NED, m, m, rad.
    eta_d, eta_d_dot, eta_d_ddot : 3 floats each
        Current reference states (see the module's state layout).

    Returns
    -------
    tuple of 9 floats
        ``(eta_d', eta_d'', eta_d''')`` flattened in the state layout order:
        the derivative of ``x[0:9]``.
    """
    x0, x1, x2 = eta_d
    v0, v1, v2 = eta_d_dot
    a0, a1, a2 = eta_d_ddot
    return reference_rhs(params, r, (x0, x1, x2, v0, v1, v2, a0, a1, a2))


def _limited(c, vm, am, e, v, a):
    """Reference model with saturating velocity/acceleration (conditional integration)."""
    dpos = [0.0, 0.0, 0.0]
    dvel = [0.0, 0.0, 0.0]
    dacc = [0.0, 0.0, 0.0]
    for i in range(3):
        vi, ai = v[i], a[i]
        vs = vi if vm is None else _sat(vi, vm[i])
        as_ = ai if am is None else _sat(ai, am[i])
        j = c[3 * i] * e[i] - c[3 * i + 1] * vs - c[3 * i + 2] * as_
        # acceleration integrator at its limit and pushed outwards: stop it
        if am is not None and ((ai >= am[i] and j > 0.0) or (ai <= -am[i] and j < 0.0)):
            j = 0.0
        # velocity integrator at its limit and accelerated outwards: stop it
        dv = as_
        if vm is not None and ((vi >= vm[i] and dv > 0.0) or (vi <= -vm[i] and dv < 0.0)):
            dv = 0.0
            # the acceleration state has no effect while the velocity is held;
            # let it decay instead of winding up (rate (2 zeta + 1) w)
            if j * ai > 0.0:
                j = -c[3 * i + 2] * ai
        dpos[i] = vs
        dvel[i] = dv
        dacc[i] = j
    return (*dpos, *dvel, *dacc)


def reference_rhs(params, r, x):
    """Same as :func:`reference_derivative` with the 9 states as one flat sequence ``x``
    (``x[0:9]``; further entries, e.g. the rest of a controller's state, are ignored)."""
    c = params._coef
    x0, x1, x2, v0, v1, v2, a0, a1, a2 = x[0:9]
    e0 = r[0] - x0
    e1 = r[1] - x1
    e2 = wrap_angle(r[2] - x2)  # shortest angle
    vm = params.v_max
    am = params.a_max
    if vm is None and am is None:
        return (
            v0, v1, v2,
            a0, a1, a2,
            c[0] * e0 - c[1] * v0 - c[2] * a0,
            c[3] * e1 - c[4] * v1 - c[5] * a1,
            c[6] * e2 - c[7] * v2 - c[8] * a2,
        )
    return _limited(c, vm, am, (e0, e1, e2), (v0, v1, v2), (a0, a1, a2))


def settled_state(pose):
    """The 9-state of a reference model settled at ``pose`` (velocity, acceleration zero).

    This is the jump map of the thesis's "reset of the reference model" (section 4.3):
    switching to a secondary reference model that has long settled at its set-point
    is the same as ``x+ = settled_state(p_reset)`` (and then ``r+ = final pose``).
    """
    n, e, psi = pose
    return (float(n), float(e), float(psi), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
