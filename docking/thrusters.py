"""Thruster module: saturation and first-order lag of the generalised thrust.

The thesis's thruster module (section 5.1.1) has no thrust allocation: the
commanded generalised force ``tau_cmd = (X, Y, N)`` [N, N, N m] is saturated
component-wise at ``tau_max`` and passed through a first-order lag (5.1)-(5.2)::

    T tau' + tau = sat(tau_cmd),   sat_i(x) = min(max(x, -tau_max_i), tau_max_i)

with ``T = 0.5 s`` and ``tau_max = (10 N, 10 N, 12 N m)`` for Cybership 3. The
produced thrust ``tau`` is a continuous state of the closed loop.

Allocation later
----------------
:class:`GeneralisedThrust` is the actuator model the closed loop calls through
two members, ``n_states`` and ``produced_rate(tau, tau_cmd)``; ``tau`` is
the actuator's own state block (here the produced generalised force itself).
A future allocator (thruster forces, azimuth angles, rate limits per device)
can replace it with the same two members plus ``generalised_force(state)``.

Froude scaling: forces x lambda^3, moments x lambda^4, times x sqrt(lambda)
(times a density ratio for the loads).
"""

from __future__ import annotations

import dataclasses
import math
import types
from typing import Mapping

from .errors import ConfigError, check_choice, check_positive, check_triple

__all__ = ["ThrusterParams", "GeneralisedThrust", "saturate", "lag_rate", "froude_scale", "preset",
           "PRESETS"]


@dataclasses.dataclass(frozen=True)
class ThrusterParams:
    """Saturation and lag of the generalised thrust.

    Parameters
    ----------
    tau_max : (float, float, float)
        Largest |X| [N], |Y| [N], |N| [N m] the thrusters produce, each > 0.
    time_constant : float or (float, float, float)
        First-order lag T [s] of (5.1), one for all axes or one per axis, > 0.
    sources : mapping of str to str
    """

    tau_max: tuple = (10.0, 10.0, 12.0)
    time_constant: tuple = 0.5
    sources: Mapping[str, str] = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        tm = self.tau_max
        try:
            tm = tuple(tm)
        except TypeError:
            raise ConfigError("thrusters.tau_max", f"must be 3 numbers (N, N, N m), got {self.tau_max!r}") from None
        if len(tm) != 3:
            raise ConfigError("thrusters.tau_max", f"must be 3 numbers (N, N, N m), got {len(tm)}")
        units = ("N", "N", "N m")
        tm = tuple(check_positive(f"thrusters.tau_max[{i}]", x, units[i]) for i, x in enumerate(tm))
        T = check_triple("thrusters.time_constant", self.time_constant, check_positive, unit="s")
        object.__setattr__(self, "tau_max", tm)
        object.__setattr__(self, "time_constant", T)
        object.__setattr__(self, "sources", types.MappingProxyType(dict(self.sources)))

    def __hash__(self):
        return hash((self.tau_max, self.time_constant))


def saturate(tau_cmd, tau_max):
    """Component-wise saturation of a generalised force (thesis 5.1.1).

    Parameters
    ----------
    tau_cmd : sequence of 3 floats
        Commanded (X [N], Y [N], N [N m]).
    tau_max : sequence of 3 floats
        Limits, > 0.

    Returns
    -------
    tuple of 3 floats
    """
    x, y, n = tau_cmd
    ax, ay, an = tau_max
    return (ax if x > ax else (-ax if x < -ax else x),
            ay if y > ay else (-ay if y < -ay else y),
            an if n > an else (-an if n < -an else n))


def lag_rate(tau, tau_cmd, params):
    """tau' = (sat(tau_cmd) - tau) / T, thesis (5.1); a tuple [N/s, N/s, N m/s]."""
    sx, sy, sn = saturate(tau_cmd, params.tau_max)
    tx, ty, tn = params.time_constant
    return (sx - tau[0]) / tx, (sy - tau[1]) / ty, (sn - tau[2]) / tn


class GeneralisedThrust:
    """Actuator without allocation: state = produced generalised force (3,).

    Parameters
    ----------
    params : ThrusterParams

    Attributes
    ----------
    n_states : int
        Size of the actuator's state block (3).
    """

    __slots__ = ("params", "ax", "ay", "an", "kx", "ky", "kn")
    n_states = 3

    def __init__(self, params):
        if not isinstance(params, ThrusterParams):
            raise TypeError(f"params must be a ThrusterParams, got {type(params).__name__}")
        self.params = params
        self.ax, self.ay, self.an = params.tau_max
        self.kx, self.ky, self.kn = (1.0 / T for T in params.time_constant)

    def produced_rate(self, tau, tau_cmd):
        """Rate of the produced thrust (tuple of 3 floats) for state ``tau`` and command ``tau_cmd``."""
        x, y, n = tau_cmd
        ax, ay, an = self.ax, self.ay, self.an
        x = ax if x > ax else (-ax if x < -ax else x)
        y = ay if y > ay else (-ay if y < -ay else y)
        n = an if n > an else (-an if n < -an else n)
        return (self.kx * (x - tau[0]), self.ky * (y - tau[1]), self.kn * (n - tau[2]))

    def generalised_force(self, tau):
        """The body-frame load (X, Y, N) the state ``tau`` produces (here: ``tau`` itself)."""
        return tau[0], tau[1], tau[2]

    def saturate(self, tau_cmd):
        """sat(tau_cmd) with this actuator's limits."""
        return saturate(tau_cmd, self.params.tau_max)


def froude_scale(params, lam, rho_ratio=1.0):
    """Froude-scale thruster limits and lag: forces x k lam^3, moment x k lam^4, T x sqrt(lam).

    Parameters
    ----------
    params : ThrusterParams
    lam : float
        Geometric scale (> 0).
    rho_ratio : float
        Density ratio k applied to the loads.
    """
    lam = check_positive("scale", lam)
    k = check_positive("scale.rho_ratio", rho_ratio)
    X, Y, N = params.tau_max
    src = dict(params.sources)
    src["scaling"] = f"Froude-scaled with lambda = {lam:g}, rho ratio {k:g}"
    return ThrusterParams(tau_max=(X * k * lam ** 3, Y * k * lam ** 3, N * k * lam ** 4),
                          time_constant=tuple(T * math.sqrt(lam) for T in params.time_constant),
                          sources=src)


def _cs3():
    return ThrusterParams(tau_max=(10.0, 10.0, 12.0), time_constant=0.5, sources={
        "tau_max": "Steinsvik (2019) section 5.1.1, tau_max = [10, 10, 12]^T (N, N, N m)",
        "time_constant": "Steinsvik (2019) (5.1)-(5.2), T = 0.5 s for surge, sway and yaw",
    })


def _psv():
    return froude_scale(_cs3(), 30.0)


PRESETS = {"cs3": _cs3, "psv": _psv}


def preset(name):
    """Thrusters of a named vessel: ``"cs3"`` or ``"psv"`` (cs3 Froude-scaled, lambda = 30)."""
    check_choice("thrusters.preset", name, tuple(PRESETS))
    return PRESETS[name]()
