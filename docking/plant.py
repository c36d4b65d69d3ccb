"""The docking plant: vessel + thrusters + quay contact + wind + current, as one hybrid subsystem.

:func:`make_plant` builds it from a scenario (or keywords); its input is the commanded
generalised force and its output the signals of :data:`docking.layout.PLANT_OUTPUT`, by name
and unit:

====== ====== =================================================
 name   unit   meaning
====== ====== =================================================
 N      m      north position of the reference point (NED)
 E      m      east position (NED)
 psi    rad    heading, clockwise from north
 u_b    m/s    surge velocity (body frame)
 v_b    m/s    sway velocity (body frame)
 r_b    rad/s  yaw rate
 t      s      time
 Xw     N      wind force, surge (body frame)
 Yw     N      wind force, sway (body frame)
 Nw     N m    wind moment, yaw
 tau_X  N      produced surge thrust (after saturation and lag)
 tau_Y  N      produced sway thrust
 tau_N  N m    produced yaw moment
 Vc_N   m/s    current at the vessel, north (NED), :meth:`Plant.current_at`
 Vc_E   m/s    current at the vessel, east
====== ====== =================================================

The wind signals ``Xw, Yw, Nw`` are the load of the wind *after* the quay's shelter
(``wind.shelter_height``, :meth:`Plant.wind_at`), so a feed-forward reading them sees the
sheltered wind.

Input ``X_c, Y_c, N_c`` (N, N, N m, body frame): the commanded force, saturated at the
thrusters' ``tau_max`` and lagged by their ``time_constant`` (thesis 5.1-5.2).

State: :data:`docking.layout.PLANT_STATE` followed by 4 contact states per wall
(:data:`docking.layout.CONTACT_STATE`). Models: vessel (thesis 2.5-2.6), thrusters (5.1-5.2),
quay contact (2.8-2.10, or the rigid/fender models, :mod:`docking.quay`), Blendermann wind
loads on the relative wind (:mod:`docking.wind`) with the quay's shelter, a current (uniform, or
turned along the walls near them).

Example: a plain :func:`hybrid.composite.connect` with a user block::

    >>> import numpy as np, hybrid
    >>> from hybrid.composite import HybridSubsystem, connect
    >>> import docking
    >>> plant = docking.make_plant(vessel="cs3", wind={"speed": 0.0})
    >>> hold = HybridSubsystem(None, None, output=lambda x, u: -5.0 * np.asarray(u), state_dim=0,
    ...                        input_dim=3, output_dim=3, input_names=("N", "E", "psi"),
    ...                        name="hold", feedthrough=True)
    >>> loop = connect([plant, hold], {"plant.u": "hold.y", "hold.u": "plant.y[0:3]"})
    >>> sol = hybrid.solve(loop, loop.initial_state(plant=plant.x0), (0.0, 5.0), 10)
    >>> str(sol.termination)
    'T_END'
"""

from __future__ import annotations

import math

import numpy as np

from hybrid.composite import HybridSubsystem
from hybrid.sets import Sublevel

from . import registry as _registry
from . import scenario as _scenario
from . import thrusters as _thrusters
from . import vessel as _vessel
from .errors import ConfigError
from .layout import PLANT_INPUT, PLANT_OUTPUT, PLANT_STATE
from .wind import Wind, WindParams, current_load, current_velocity_ned, quay_current, shelter_factor, wind_load

__all__ = ["Plant", "make_plant", "plant_config", "vessel_preset_scale"]

# plant state indices, by name (docking.layout.PLANT_STATE)
_PS = PLANT_STATE
_N, _E, _PSI, _U, _V, _R = _PS.N, _PS.E, _PS.psi, _PS.u_b, _PS.v_b, _PS.r_b
_TX, _TY, _TN, _T = _PS.tau_X, _PS.tau_Y, _PS.tau_N, _PS.t
_NU = _PS.slice("u_b", "r_b")
_ETA = _PS.slice("N", "psi")
_POSE_VEL = _PS.slice("N", "r_b")
_TAU = _PS.slice("tau_X", "tau_N")
_Z0 = len(_PS)


class Plant:
    """Vessel + thrusters + quay + wind as pure functions of the plant state.

    Parameters
    ----------
    vessel : docking.vessel.VesselParams
    thrusters : docking.thrusters.ThrusterParams
    quay : docking.quay.Quay
    wind : docking.wind.Wind
    windage : docking.wind.WindageParams
    current : (float, float)
        Free-stream current velocity in NED, m/s.
    shelter_height : float
        Height [m] of the quay structure that shelters the vessel from wind blowing off the quay
        (``wind.shelter_height``, :func:`docking.wind.shelter_factor`); 0: no shelter.
    current_decay : float or None
        ``current.wall_decay`` [m]: near a wall the current turns along it
        (:func:`docking.wind.quay_current`); None: uniform current.

    Attributes
    ----------
    tau_max : tuple of 3 floats
        Thrust limits (N, N, N m).
    state_names : tuple of str
    """

    def __init__(self, vessel, thrusters, quay, wind, windage, current=(0.0, 0.0), shelter_height=0.0,
                 current_decay=None):
        self.vessel = vessel
        self.thrusters = thrusters
        self.quay = quay
        self.walls = tuple(quay.walls)
        self.wind = wind
        self.windage = windage
        self.n_z = quay.n_z
        self.state_names = PLANT_STATE.names + tuple(quay.state_names)
        self.n = len(self.state_names)
        tmax = np.broadcast_to(np.asarray(thrusters.tau_max, float), (3,))
        tc = np.broadcast_to(np.asarray(thrusters.time_constant, float), (3,))
        self.tau_max = tuple(float(v) for v in tmax)
        self._tmax = self.tau_max          # kept for callers of the earlier private name
        self._itc = tuple(1.0 / float(v) for v in tc)
        self._speed_dir = wind.speed_direction
        self._wkey, self._wval = None, (0.0, 0.0, 0.0)
        self._vd = quay.vd
        # constant current (NED, m/s): damping acts on the velocity relative to the water
        self.current = (float(current[0]), float(current[1]))
        self._has_current = self.current != (0.0, 0.0)
        self.shelter_height = float(shelter_height)
        self.current_decay = None if current_decay is None else float(current_decay)
        self._free_fast = quay.rests_when_free
        # plant-state indices of the walls' mode slots
        self._mode_idx = tuple(_Z0 + 4 * i for i in range(quay.n_walls))
        self._zero_z = (0.0,) * quay.n_z
        # with every wall free the quay's jump guard needs neither the velocity nor the load
        self._free_guard_fast = quay.free_guard_pose_only

    def initial_state(self, pose, velocity=(0.0, 0.0, 0.0), t0=0.0):
        """Plant state at ``pose`` (N, E, psi: m, m, rad) and body ``velocity``, thrust zero."""
        z = self.quay.initial_state(pose)
        return np.array(list(pose) + list(velocity) + [0.0, 0.0, 0.0, t0] + list(z))

    def wind_body(self, xl):
        """Wind load (X, Y, N) in the body frame at plant state ``xl`` (N, N, N m), after the quay's
        shelter (:meth:`wind_at`)."""
        if self.shelter_height > 0.0:
            key = (xl[_T], xl[_PSI], xl[_U], xl[_V], xl[_N], xl[_E])
        else:
            key = (xl[_T], xl[_PSI], xl[_U], xl[_V])
        if key == self._wkey:          # output and flow at the same point share one evaluation
            return self._wval
        V, b = self._speed_dir(xl[_T])
        if V != 0.0 and self.shelter_height > 0.0:
            V *= shelter_factor(xl[_N], xl[_E], b, self.walls, self.shelter_height)
        w = (0.0, 0.0, 0.0) if V == 0.0 else wind_load(V, b, xl[_PSI], xl[_U], xl[_V], self.windage)
        self._wkey, self._wval = key, w
        return w

    def wind_at(self, xl):
        """The wind at the vessel at plant state ``xl``: ``(V [m/s], beta_w [rad], factor)``, the
        speed after the quay's shelter, the direction it blows to and the shelter factor
        (:func:`docking.wind.shelter_factor`; 1 without shelter). A public signal for controllers."""
        V, b = self._speed_dir(xl[_T])
        f = shelter_factor(xl[_N], xl[_E], b, self.walls, self.shelter_height)
        return V * f, b, f

    def current_at(self, xl):
        """The current at the vessel at plant state ``xl``: ``(v_cN, v_cE)`` [m/s] NED, turned along a
        nearby wall if ``current.wall_decay`` is set (:func:`docking.wind.quay_current`)."""
        if self.current_decay is None:
            return self.current
        return quay_current(xl[_N], xl[_E], self.current, self.walls, self.current_decay)

    def current_body(self, xl):
        """The current at the vessel in the body frame, ``R(psi)^T v_c`` (u_c, v_c) [m/s]."""
        cN, cE = self.current_at(xl)
        c, s = math.cos(xl[_PSI]), math.sin(xl[_PSI])
        return (c * cN + s * cE, -s * cN + c * cE)

    def _ext(self, xl):
        """The body-frame load of everything but the quay (thrust + wind [+ current]) at ``xl``."""
        w = self.wind_body(xl)
        if not self._has_current:
            return (xl[_TX] + w[0], xl[_TY] + w[1], xl[_TN] + w[2])
        # the damping acts on the velocity relative to the water: the current's load (docking.wind)
        return current_load(self._vd.hydro, xl[_U], xl[_V], xl[_R], xl[_PSI], *self.current_at(xl),
                            base=(xl[_TX] + w[0], xl[_TY] + w[1], xl[_TN] + w[2]))

    def flow(self, x, u):
        xl = x if type(x) is list else x.tolist()
        ul = u if type(u) is list else u.tolist()
        ext = self._ext(xl)
        psi, uu, vv, rr = xl[_PSI], xl[_U], xl[_V], xl[_R]
        free = self._free_fast
        if free:
            for k in self._mode_idx:
                if xl[k] > 0.5:
                    free = False
                    break
        if free:
            # every wall free and the model at rest when free: no contact force, the contact states rest
            nu_dot = self._vd.accel(uu, vv, rr, ext[0], ext[1], ext[2])
            zdot = self._zero_z
        else:
            nu_dot, _, zdot = self.quay.flow(xl[_ETA], xl[_NU], xl[_Z0:], ext)
        c, s = math.cos(psi), math.sin(psi)
        tm, itc = self.tau_max, self._itc
        c0, c1, c2 = ul[0], ul[1], ul[2]
        l0, l1, l2 = tm
        c0 = l0 if c0 > l0 else (-l0 if c0 < -l0 else c0)
        c1 = l1 if c1 > l1 else (-l1 if c1 < -l1 else c1)
        c2 = l2 if c2 > l2 else (-l2 if c2 < -l2 else c2)
        out = [c * uu - s * vv, s * uu + c * vv, rr, nu_dot[0], nu_dot[1], nu_dot[2],
               (c0 - xl[_TX]) * itc[0], (c1 - xl[_TY]) * itc[1], (c2 - xl[_TN]) * itc[2], 1.0]
        out += zdot
        return out

    def output(self, x):
        """The plant output (:data:`docking.layout.PLANT_OUTPUT` order) as a list."""
        xl = x if type(x) is list else x.tolist()
        w = self.wind_body(xl)
        cN, cE = self.current if self.current_decay is None else self.current_at(xl)
        return xl[_POSE_VEL] + [xl[_T], w[0], w[1], w[2], xl[_TX], xl[_TY], xl[_TN], cN, cE]

    def contact_guard(self, x):
        xl = x if type(x) is list else x.tolist()
        if self._free_guard_fast:
            for k in self._mode_idx:
                if xl[k] > 0.5:
                    break
            else:                  # every wall free: the guard needs neither the velocity nor the load
                return -self.quay.free_jump_guard(xl[_ETA], xl[_Z0:])
        # the load (wind, thrust) only where a transition reads a wall's multiplier
        return -self.quay.contact_jump_guard(xl[_ETA], xl[_NU], xl[_Z0:], lambda: self._ext(xl))

    def jump(self, x, u):
        xl = x if type(x) is list else x.tolist()
        ext = self._ext(xl)
        nu, z = self.quay.jump(xl[_ETA], xl[_NU], xl[_Z0:], ext)
        return np.array(xl[_ETA] + list(nu) + xl[_TX:_Z0] + list(z))

    def contact(self, xl):
        """Per-wall contact outputs (:class:`docking.quay.ContactOutput`) at one plant state (list)."""
        ext = self._ext(xl)
        return self.quay.outputs(xl[_ETA], xl[_NU], xl[_Z0:], ext)

    def contact_force(self, xl):
        """Contact force (X, Y, N) on the vessel at one plant state, body frame."""
        ext = self._ext(xl)
        return self.quay.contact_force(xl[_ETA], xl[_NU], xl[_Z0:], ext)

    def subsystem(self, name="plant"):
        """The plant as a :class:`hybrid.composite.HybridSubsystem` (signal names of the module doc)."""
        sub = HybridSubsystem(self.flow, self.jump, jump_set=Sublevel(self.contact_guard, name="quay"),
                              output=self.output, state_dim=self.n, input_dim=len(PLANT_INPUT),
                              output_dim=len(PLANT_OUTPUT), state_names=self.state_names,
                              input_names=PLANT_INPUT.names, output_names=PLANT_OUTPUT.names, name=name,
                              lists=True)
        sub.model = self
        sub.units = {**PLANT_OUTPUT.units, **PLANT_INPUT.units}
        return sub


def vessel_preset_scale(config):
    """How many times the full-size ship is larger than the vessel as simulated (>= 1).

    ``preset.scale / scale``; :class:`~docking.errors.ConfigError` naming ``scale`` if the
    scenario's Froude factor makes the vessel larger than full size.
    """
    preset = _registry.VESSELS.get(config["vessel"]["preset"])
    lam = float(config["scale"])
    s = preset.scale / lam
    if not 1.0 <= s <= 1000.0:
        raise ConfigError("scale", f"makes the {preset.name} vessel larger than full size (1:{s:g}); "
                          f"allowed up to {preset.scale:g}")
    return s


def plant_config(config=None, *, vessel=None, scale=None, quay=None, wind=None, current=None,
                 sensors=None, sim=None):
    """A resolved scenario from ``config`` (name, path, raw or resolved dict) and keyword overrides."""
    raw = {} if config is None else config
    if not isinstance(raw, dict):
        raw = _scenario.load(raw)
    over = {}
    if vessel is not None:
        over["vessel.preset"] = vessel
    if scale is not None:
        over["scale"] = scale
    for table, kw in (("quay", quay), ("wind", wind), ("current", current), ("sim", sim)):
        if kw is None:
            continue
        if not isinstance(kw, dict):
            raise ConfigError(table, f"must be a dict of {table} keys, got {kw!r}")
        for k, v in kw.items():
            over[f"{table}.{k}"] = v
    if sensors is not None:
        over["control.observer"] = sensors
    return _scenario.resolve(_scenario.apply_overrides(raw, {k: v for k, v in over.items()}))


def make_plant(config=None, *, vessel=None, scale=None, quay=None, wind=None, current=None, sensors=None,
               walls=None, name="plant"):
    """The plant subsystem of a scenario: vessel, thrusters, quay, wind and current.

    Parameters
    ----------
    config : str, path or dict, optional
        A shipped scenario name, a TOML file, or a (raw or resolved) scenario dict; default: the
        defaults of :mod:`docking.scenario` (Cybership 3 at the thesis's corner quay, no wind).
    vessel : str, optional
        ``vessel.preset``: a registered :class:`docking.VesselPreset` name (cs3, cybership2, psv).
    scale : float, optional
        Froude factor applied to the whole scenario (``scale``).
    quay, wind, current : dict, optional
        Keys of those scenario tables, e.g. ``wind={"speed": 2.7, "direction_from": 180}``
        (SI, angles in degrees, see ``docs/scenario-keys.md``).
    sensors : bool, optional
        ``control.observer``: the closed loop feeds the controller the observer's estimates.
        The plant itself is the same; :func:`docking.run` adds the sensor and observer blocks.
    walls : sequence of docking.quay.Wall, optional
        The quay's walls (m, rad, as simulated: after the Froude scale) instead of those through
        ``quay.position`` at ``quay.beta``: walls through several points, e.g. two quays (the
        ferry, :mod:`docking.ferry`). The contact model and its keys are still ``[quay]``'s.
    name : str
        The subsystem's name in connections.

    Returns
    -------
    hybrid.composite.HybridSubsystem
        Input ``X_c, Y_c, N_c`` (N, N, N m), outputs named as in the module docstring, state
        :data:`docking.layout.PLANT_STATE` + contact states. Extra attributes: ``model`` (the
        :class:`Plant`: ``vessel``, ``thrusters``, ``walls``, ``tau_max``, ...), ``units``
        (``{signal: unit}``), ``config`` (the resolved scenario), ``physical`` (the same after the
        Froude scale) and ``x0`` (the plant state at the scenario's start pose and velocity).

    Raises
    ------
    docking.errors.ConfigError
        For a bad key or value.
    """
    from .quay import make_quay

    cfg = config if (isinstance(config, dict) and vessel is scale is quay is wind is current is sensors is None
                     and _is_resolved(config)) else plant_config(config, vessel=vessel, scale=scale, quay=quay,
                                                                 wind=wind, current=current, sensors=sensors)
    phys = _scenario.scaled(cfg)
    lam = float(cfg["scale"])
    preset = _registry.VESSELS.get(cfg["vessel"]["preset"])
    base = preset.vessel()
    ves = _vessel.froude_scale(base, lam) if lam != 1.0 else base
    thr = _thrusters_for(preset, base, phys, lam)
    if walls is None:
        quay_model = make_quay(phys["quay"], ves, thr)
    else:
        quay_model = _registry.CONTACT_MODELS.get(phys["quay"]["model"]).build(tuple(walls), ves, thr, phys["quay"])
    w = phys["wind"]
    wind_obj = Wind(WindParams(speed=w["speed"], direction_from=w["direction_from"], onset=w["onset"],
                               spectrum=w["spectrum"], seed=w["seed"], scale=vessel_preset_scale(cfg),
                               f_max=w["f_max"], dt=0.2 / w["f_max"],
                               duration=max(phys["sim"]["t_end"] * 1.05, 10.0)))
    cur = phys["current"]
    plant = Plant(ves, thr, quay_model, wind_obj, preset.windage_params(ves),
                  current=current_velocity_ned(cur["speed"], cur["direction_to"]),
                  shelter_height=w["shelter_height"], current_decay=cur["wall_decay"])
    sub = plant.subsystem(name)
    s = phys["start"]
    pose = (s["pose"][0], s["pose"][1], math.radians(s["pose"][2]))
    vel = (s["velocity"][0], s["velocity"][1], math.radians(s["velocity"][2]))
    sub.config, sub.physical = cfg, phys
    sub.pose0, sub.velocity0 = pose, vel
    sub.x0 = plant.initial_state(pose, vel)
    return sub


def _is_resolved(cfg):
    return all(k in cfg for k in _scenario.DEFAULTS) and isinstance(cfg.get("sim"), dict) \
        and all(k in cfg["sim"] for k in _scenario.DEFAULTS["sim"])


def _thrusters_for(preset, base_vessel, cfg, lam):
    """The preset's thrusters, Froude-scaled by ``lam``, with the scenario's ``thrusters.*`` overrides."""
    t = cfg["thrusters"]
    thr = preset.thruster_params(base_vessel)
    if lam != 1.0:
        thr = _thrusters.froude_scale(thr, lam)
    kw = {}
    if t["tau_max"] is not None:
        kw["tau_max"] = tuple(t["tau_max"])
    if t["time_constant"] is not None:
        kw["time_constant"] = t["time_constant"]
    if kw:
        thr = _thrusters.ThrusterParams(**{"tau_max": thr.tau_max, "time_constant": thr.time_constant, **kw})
    return thr
