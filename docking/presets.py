"""Vessel presets: parameters, thrusters, windage, length scale and source of one vessel together.

A :class:`VesselPreset` is what ``vessel.preset`` names. The closed loop asks it for

* :meth:`VesselPreset.params`: the 3-DOF model (:class:`docking.vessel.VesselParams`) at the
  preset's own size;
* :meth:`VesselPreset.thrusters`: the generalised thrust limits and lag
  (:class:`docking.thrusters.ThrusterParams`) at the preset's own size;
* :meth:`VesselPreset.windage`: the wind areas (:class:`docking.wind.WindageParams`) of the
  vessel as simulated (after the scenario's Froude scale);
* :attr:`VesselPreset.scale`: how many times the full-size ship is larger (the Froude factor of
  the preset; 1 for a full-size ship), used for wind gusts, observer noise and full-scale reports.

A new vessel is one file with one preset and one registration::

    from docking import VesselPreset, register_vessel
    from docking.vessel import VesselParams

    register_vessel(VesselPreset(name="tug", params=lambda: VesselParams(...), scale=1.0,
                                 source="..."))

Built-in presets (names fixed: scenario files use them):

``cs3``
    Cybership 3, the thesis's 1:30 model (Steinsvik 2019, appendix B).
``cybership2``
    Cybership II, 1:70 (Skjetne, Smogeli & Fossen 2004).
``psv``
    cs3 Froude-scaled to full size (lambda = 30).
"""

from __future__ import annotations

import dataclasses
from typing import Callable, Optional

from . import registry as _registry
from . import thrusters as _thrusters
from . import vessel as _vessel
from .errors import ConfigError
from .wind import CS3_WINDAGE

__all__ = ["VesselPreset", "register_vessel", "get_vessel", "windage_from_cs3", "thrusters_from_cs3",
           "CS3", "CYBERSHIP2", "PSV"]


def windage_from_cs3(vessel):
    """Windage areas of ``vessel``: the cs3 calibration (:data:`docking.wind.CS3_WINDAGE`) scaled by
    the length ratio squared (areas) and the length ratio (lateral centre). Assumed, because no wind
    data are published for the other vessels: geometric similarity with cs3."""
    k = vessel.L_oa / CS3_WINDAGE.L_oa
    return CS3_WINDAGE.replace(A_Fw=CS3_WINDAGE.A_Fw * k * k, A_Lw=CS3_WINDAGE.A_Lw * k * k,
                               L_oa=vessel.L_oa, s_L=CS3_WINDAGE.s_L * k)


def thrusters_from_cs3(vessel):
    """Thrusters of ``vessel`` (at its own size): cs3's, Froude-scaled by the ratio of the lengths
    between perpendiculars. Assumed, because no thrust limits are published for the vessel."""
    ratio = vessel.L_pp / _vessel.preset("cs3").L_pp
    return _thrusters.froude_scale(_thrusters.preset("cs3"), ratio)


@dataclasses.dataclass(frozen=True)
class VesselPreset:
    """One vessel a scenario can name by ``vessel.preset``.

    Parameters
    ----------
    name : str
        The ``vessel.preset`` value.
    params : callable
        ``() -> docking.vessel.VesselParams`` at the preset's own size (SI).
    scale : float
        Full-size ship length / preset length (Froude factor), >= 1; 1 for a full-size ship.
    thrusters : callable or None
        ``(params) -> docking.thrusters.ThrusterParams`` at the preset's own size; None:
        :func:`thrusters_from_cs3`.
    windage : callable or None
        ``(params) -> docking.wind.WindageParams`` for the vessel as simulated (``params`` after
        the scenario's Froude scale); None: :func:`windage_from_cs3`.
    source : str
        Where the numbers come from (paper, thesis section, or "assumed, because ...").
    """

    name: str
    params: Callable
    scale: float = 1.0
    thrusters: Optional[Callable] = None
    windage: Optional[Callable] = None
    source: str = ""

    def __post_init__(self):
        if not callable(self.params):
            raise ConfigError("vessel.preset", f"{self.name}: params must be a callable returning "
                              f"VesselParams, got {self.params!r}")
        if not (isinstance(self.scale, (int, float)) and self.scale >= 1.0):
            raise ConfigError("vessel.preset", f"{self.name}: scale must be a number >= 1 (full size / "
                              f"preset size), got {self.scale!r}")

    def vessel(self):
        """The vessel's parameters at the preset's size."""
        from .vessel import VesselParams
        v = self.params()
        if not isinstance(v, VesselParams):
            raise ConfigError("vessel.preset", f"{self.name}: params() must return a docking.vessel.VesselParams, "
                                               f"got {type(v).__name__}")
        return v

    def thruster_params(self, vessel=None):
        """Thrusters at the preset's size (``vessel``: its parameters, computed if None)."""
        vessel = self.vessel() if vessel is None else vessel
        return (self.thrusters or thrusters_from_cs3)(vessel)

    def windage_params(self, vessel):
        """Windage of ``vessel`` (the simulated, possibly Froude-scaled, parameters)."""
        return (self.windage or windage_from_cs3)(vessel)


def register_vessel(preset, *, replace=False):
    """Register a :class:`VesselPreset` under its name; returns it."""
    if not isinstance(preset, VesselPreset):
        raise TypeError(f"register_vessel takes a docking.VesselPreset, got {type(preset).__name__}")
    return _registry.VESSELS.register(preset.name, preset, replace=replace)


def get_vessel(name):
    """The :class:`VesselPreset` named ``name`` (ConfigError naming ``vessel.preset`` if unknown)."""
    return _registry.VESSELS.get(name)


CS3 = VesselPreset(
    name="cs3", params=_vessel.PRESETS["cs3"], scale=30.0,
    thrusters=lambda v: _thrusters.preset("cs3"), windage=windage_from_cs3,
    source="Cybership 3, 1:30 model of a PSV: Steinsvik (2019) appendix B; thrusters section 5.1.1; "
           "windage calibrated in docking.wind")
CYBERSHIP2 = VesselPreset(
    name="cybership2", params=_vessel.PRESETS["cybership2"], scale=70.0,
    thrusters=thrusters_from_cs3, windage=windage_from_cs3,
    source="Cybership II, 1:70: Skjetne, Smogeli & Fossen (2004); thrusters and windage assumed "
           "(cs3's, Froude-scaled by length)")
PSV = VesselPreset(
    name="psv", params=_vessel.PRESETS["psv"], scale=1.0,
    thrusters=lambda v: _thrusters.preset("psv"), windage=windage_from_cs3,
    source="cs3 Froude-scaled to full size, lambda = 30 (thesis: CS3 is a 1:30 model of a PSV)")

for _p in (CS3, CYBERSHIP2, PSV):
    _registry.VESSELS.register(_p.name, _p)
