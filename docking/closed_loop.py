"""The docking closed loop: plant and a controller composed into one HybridSystem.

Data flow (docs/design.md §2): resolved scenario -> :func:`build` -> :class:`ClosedLoop`
(a :class:`hybrid.composite.CompositeSystem` plus its initial state) ->
``hybrid.solve`` -> solution -> :mod:`docking.metrics` / :mod:`docking.plots`.

Subsystems (wired once by :func:`hybrid.composite.connect`):

``plant``
    :func:`docking.make_plant`: vessel (2.5)-(2.6) + thrusters (5.1-5.2) + quay contact
    (2.8)-(2.10 or the rigid/fender models) + wind (Blendermann loads on relative wind).
    Input: the commanded force. Output: :data:`docking.layout.PLANT_OUTPUT`.
the controller (``ctrl`` for the thesis's)
    the scenario's ``control.controller`` (:mod:`docking.platform`); by default ``"thesis"``,
    :class:`docking.supervisor.DockingController`: reference model, PID integrator, supervisor
    mode and its memories. Its inputs are wired by name from the plant's outputs (or, for the
    pose and velocity with ``control.observer = true``, from the observer's estimates).
``sensor``, ``observer`` (only with ``control.observer = true``)
    position/heading measurements sampled at a fixed rate with seeded noise (a timer jump), and
    the Fossen & Strand (1999) passive observer.
"""

from __future__ import annotations

import math

import numpy as np

from hybrid.composite import HybridSubsystem, connect

from . import platform as _platform
from . import registry as _registry
from .controllers import BerthingParams, WindFeedforwardParams, dp_gains, thesis_bias
from .layout import ESTIMATED, PLANT_OUTPUT, PLANT_STATE
from .plant import Plant, make_plant
from .reference import ReferenceParams
from .supervisor import CTRL_LAYOUT, AbortParams, DockingController
from .unberthing import get_method

__all__ = ["Plant", "ClosedLoop", "build", "thesis_controller", "THESIS", "PLANT_BASE", "PLANT_OUTPUT",
           "PRESET_SCALE"]

#: The plant's own state names (docking.layout.PLANT_STATE), kept under their earlier name.
PLANT_BASE = PLANT_STATE.names


class _PresetScale:
    """``{preset: full size / preset size}`` read from the vessel registry (the earlier ``PRESET_SCALE``)."""

    def __getitem__(self, name):
        return _registry.VESSELS.get(name).scale

    def __contains__(self, name):
        return name in _registry.VESSELS

    def keys(self):
        return _registry.VESSELS.names()

    def items(self):
        return tuple((n, p.scale) for n, p in _registry.VESSELS.items())

    def __iter__(self):
        return iter(self.keys())

    def __repr__(self):
        return repr(dict(self.items()))


#: Froude scale of each vessel preset relative to full size, from :data:`docking.registry.VESSELS`.
PRESET_SCALE = _PresetScale()


class ClosedLoop:
    """The assembled closed loop of one scenario.

    Attributes
    ----------
    config : dict
        The resolved scenario (as given, before Froude scaling).
    physical : dict
        The same with ``scale`` applied: the numbers the simulation uses.
    system : hybrid.composite.CompositeSystem
    x0 : ndarray
    plant : docking.plant.Plant
        The plant model (``plant_subsystem`` is its subsystem).
    controller : object
        The controller's model object when its subsystem has one (``subsystem.model``; the
        thesis's :class:`~docking.supervisor.DockingController`); else a stand-in whose
        ``subsystem`` is the controller's subsystem.
    controller_spec : docking.platform.Controller
    ctrl_name : str
        The controller subsystem's name in the composite.
    mode_names : tuple of str
        The controller's modes, numbered from 1.
    phases : dict
        ``{phase: mode number}`` of the phases the controller declares.
    walls : tuple of docking.quay.Wall
    vessel : docking.vessel.VesselParams
    """

    def __init__(self, config, physical, system, x0, plant, controller, walls, vessel, *, spec=None,
                 ctrl_name="ctrl", ctrl_sub=None, plant_subsystem=None):
        self.config = config
        self.physical = physical
        self.system = system
        self.x0 = x0
        self.plant = plant
        self.controller = controller
        self.controller_spec = spec
        self.ctrl_name = ctrl_name
        self.ctrl_subsystem = ctrl_sub
        self.plant_subsystem = plant_subsystem
        self.walls = walls
        self.vessel = vessel
        self.plant_slice = system.slice("plant")
        self.ctrl_slice = system.slice(ctrl_name)
        self.obs = "observer" in [s.name for s in system.subsystems]
        cfg = physical
        self.mode_names = spec.mode_names(cfg) if spec is not None else ("control",)
        self.phases = spec.phase_numbers(cfg) if spec is not None else {}

    @property
    def state_names(self):
        return self.system.state_names

    def index(self, name):
        return self.system.state_names.index(name)

    def solve(self, **overrides):
        """Integrate with the scenario's ``sim`` settings (keywords override them)."""
        import hybrid
        sim = self.physical["sim"]
        kw = dict(rtol=sim["rtol"], atol=sim["atol"], max_step=sim["max_step"], method=sim["method"],
                  j_max=100_000)
        kw.update(overrides)
        j_max = kw.pop("j_max")
        return hybrid.solve(self.system, self.x0, (0.0, sim["t_end"]), j_max, **kw)

    # -- signals for metrics and plots ----------------------------------------------------------
    def controller_input(self, x):
        """The controller's input at a composite state (plant output, or observer estimates)."""
        return self.system.inputs(x)[self.ctrl_name]

    def mode_of(self, X):
        """Mode numbers (1-based into :attr:`mode_names`) of composite states ``X`` (n, dim)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        spec = self.controller_spec
        if spec is None or spec.mode_state is None:
            return np.ones(X.shape[0], dtype=int)
        col = self.index(f"{self.ctrl_name}.{spec.mode_state}")
        return np.rint(X[:, col]).astype(int)

    def _ctrl_input_rows(self):
        """Plant-output indices that form the controller's input (``0 .. m-1``), or None.

        Read from the composite's resolved wiring
        (:meth:`hybrid.composite.CompositeSystem.input_sources`): when the controller's ``m``
        inputs are driven, in order, by the plant's first ``m`` outputs, and the plant's output
        is a function of its state alone (no feedthrough; a block written on lists), the
        controller's input at a state is ``plant.output(state)[:m]``, the values
        :meth:`hybrid.composite.CompositeSystem.inputs` routes (as floats; same values, fewer
        calls). Otherwise (an observer, any other wiring) None: :meth:`controller_input` is used.
        """
        if hasattr(self, "_ctrl_rows"):
            return self._ctrl_rows
        rows = None
        psub, csub = self.plant_subsystem, self.ctrl_subsystem
        if psub is not None and csub is not None and psub.lists and not psub.feedthrough \
                and psub.output is not None and getattr(psub, "_output_of_u", None) is None \
                and self.system.input_sources(self.ctrl_name) == ((psub.name, 0, csub.input_dim),):
            rows = list(range(csub.input_dim))
        self._ctrl_rows = rows
        return rows

    def _sample_signals(self, X, contacts=None, plant_part=None):
        """The per-sample signals (those :meth:`signals` reads from the models) at states ``X`` (n, dim).

        Each row depends only on its own state: ``tau_c, tau_pid, tau_wind, tau_quay`` (n, 3),
        ``penetration`` (n, walls) and ``in_contact`` (n, walls, bool). ``contacts``: optional
        ``{plant state bytes: plant.contact(state)}`` already computed (the settled-stop rule's,
        :func:`docking.settle.settled_stop` ``keep_contacts``); a sample whose plant state has
        exactly those bytes takes them instead of calling ``plant.contact`` again.
        ``plant_part``: the plant's four, ``(tau_wind, tau_quay, penetration, in_contact)`` at
        ``X``, already computed (:meth:`signals` ``plant_from``): returned as they are, and only
        the controller's two computed.
        """
        ps, cs = self.plant_slice, self.ctrl_slice
        n = X.shape[0]
        nw = len(self.walls)
        plant = self.plant
        wind_body, contact_force, contact = plant.wind_body, plant.contact_force, plant.contact
        thesis = isinstance(self.controller, DockingController)
        rows = self._ctrl_input_rows() if thesis else None
        command = self.controller.command if thesis else None
        out_fn = self.plant_subsystem.output if rows is not None else None
        head = len(rows) if rows is not None else None
        P = X[:, ps]
        XP = P.tolist()
        XC = X[:, cs].tolist() if thesis else None
        loads = plant_part is None
        if loads and contacts:
            # the bytes of each plant state, P[k].tobytes(), cut from one copy of P in C order
            buf, w = np.ascontiguousarray(P).tobytes(), P.shape[1] * P.itemsize
            memo = contacts.get
        tc, td, wd, ct, outs = [], [], [], [], []
        for k, xp in enumerate(XP):
            # one sample's calls in this order: the plant's wind memo serves the later ones
            if thesis:
                if head is not None:
                    u = list(map(float, out_fn(xp)[:head]))     # inputs() gives floats too
                else:
                    u = np.asarray(self.controller_input(X[k]), dtype=float).tolist()
                c, d = command(XC[k], u)
                tc.append(c)
                td.append(d)
            else:
                c = self.system.inputs(X[k])["plant"]
                tc.append(c)
                td.append(c)
            if loads:
                wd.append(wind_body(xp))
                ct.append(contact_force(xp))
                o = memo(buf[k * w:(k + 1) * w]) if contacts else None
                outs.append(contact(xp) if o is None else o)

        def arr(v, m, dtype=float):
            return np.array(v, dtype=dtype).reshape(n, m)
        if not loads:
            return (arr(tc, 3), arr(td, 3)) + tuple(plant_part)
        pe = [o.penetration for os_ in outs for o in os_]
        ic = [o.in_contact for os_ in outs for o in os_]
        return (arr(tc, 3), arr(td, 3), arr(wd, 3), arr(ct, 3), arr(pe, nw), arr(ic, nw, bool))

    #: The entries of :meth:`signals` read from the plant model alone (``plant_from``).
    PLANT_SIGNALS = ("tau_wind", "tau_quay", "penetration", "in_contact")

    def signals(self, sol, *, contacts=None, plant_from=None):
        """Arrays over the samples of a solution (or any trajectory with ``t``, ``j``, ``x``).

        Keys: ``t, j`` (s, jumps); ``N, E, psi, u, v, r`` (m, m, rad, m/s, m/s, rad/s); ``tau``
        (produced thrust, (n, 3)); ``N_d, E_d, psi_d`` (the controller's reference, NaN if it
        declares none); ``sup`` (mode number, 1-based into ``mode_names``); ``tau_c``
        (commanded force); ``tau_pid`` (the thesis's DP output; the commanded force for other
        controllers); ``tau_wind``, ``tau_quay`` (body-frame loads); ``penetration`` (m, per
        wall, > 0 past it) and ``in_contact`` (per wall).

        ``contacts``: the plant's contact outputs already computed at some samples, keyed by the
        bytes of the plant state (``stop.contacts`` of :func:`docking.settle.settled_stop` with
        ``keep_contacts=True``); the same values, computed once.

        ``plant_from``: the signals of the same samples made by a closed loop whose plant gives
        the same values at them (the caller's to know: :mod:`docking.envelope.fast` shares a
        departure prefix's between runs that differ only in the controller's departure keys):
        its :data:`PLANT_SIGNALS` entries are taken (the same arrays), only the controller's
        computed (``contacts`` is then not needed). Signals of other samples (another ``t`` or
        plant state) are refused with a ValueError.
        """
        X = np.asarray(sol.x)
        ps, n = self.plant_slice, X.shape[0]
        P = X[:, ps]
        S = PLANT_STATE
        plant_part = None
        if plant_from is not None:
            if not (np.array_equal(np.asarray(plant_from["t"]), np.asarray(sol.t))
                    and np.array_equal(np.asarray(plant_from["N"]), P[:, S.N])
                    and np.array_equal(np.asarray(plant_from["E"]), P[:, S.E])):
                raise ValueError("plant_from: signals of other samples than sol's (t, N, E differ)")
            plant_part = tuple(plant_from[k] for k in self.PLANT_SIGNALS)
        tau_c, tau_dp, wind, contact, pen, in_contact = self._sample_signals(X, contacts, plant_part)
        ref = self.controller_spec.reference if self.controller_spec is not None else None
        if ref:
            R = [X[:, self.index(f"{self.ctrl_name}.{r}")] for r in ref]
        else:
            R = [np.full(n, np.nan)] * 3
        return {
            "t": np.asarray(sol.t), "j": np.asarray(sol.j),
            "N": P[:, S.N], "E": P[:, S.E], "psi": P[:, S.psi], "u": P[:, S.u_b], "v": P[:, S.v_b],
            "r": P[:, S.r_b], "tau": P[:, S.slice("tau_X", "tau_N")],
            "N_d": R[0], "E_d": R[1], "psi_d": R[2], "sup": self.mode_of(X),
            "tau_c": tau_c, "tau_pid": tau_dp, "tau_wind": wind, "tau_quay": contact,
            "penetration": pen, "in_contact": in_contact,
        }


# ------------------------------------------------------------------------------------------
# the thesis controller, the registered default
# ------------------------------------------------------------------------------------------
def thesis_docking_controller(config, plant):
    """The thesis's :class:`~docking.supervisor.DockingController` for a scaled scenario and a plant."""
    c = config["control"]
    vessel = plant.model.vessel
    gains = dp_gains(vessel.M, vessel.D, omega_n=c["dp_omega"], zeta=c["dp_zeta"])
    ref = ReferenceParams(omega_n=c["ref_omega"], zeta=c["ref_zeta"])
    m = config["mission"]
    u = config["unberthing"]
    deg = math.radians
    berth = (m["berth"][0], m["berth"][1], deg(m["berth"][2]))
    final = (m["final"][0], m["final"][1], deg(m["final"][2]))
    b = config["berthing"]
    tau_max = plant.model.tau_max
    bias = b["bias"] if b["bias"] is not None else thesis_bias(tau_max, plant.model.walls, berth[2])
    a = config["abort"]
    abort = AbortParams(enabled=a["enabled"], recontact_speed=a["recontact_speed"], lookahead=a["lookahead"],
                        slide_distance=a["slide_distance"], clear_within=a["clear_within"],
                        standoff=a["standoff"], contact_band=config["criteria"]["recontact_clearance"])
    return DockingController(
        gains, ref, plant.model.walls, berth, final, berth_switch_distance=m["berth_switch_distance"],
        quay_time=m["quay_time"], departure_time=m["departure_time"],
        berthing=BerthingParams(b_max=bias, ramp_time=b["ramp_time"]),
        method=u["method"], reset_distance=u["reset_distance"], switch=u["switch"],
        switch_distance=u["switch_distance"],
        feedforward=WindFeedforwardParams(enabled=u["wind_feedforward"], accuracy=u["feedforward_accuracy"],
                                          bias=tuple(u["feedforward_bias"])),
        adaptive_reset=u["adaptive_reset"], tau_max=tau_max, bias_clock=b["bias_clock"], hold=b["hold"],
        keep_compensation=u["keep_compensation"], reset_from=u["reset_from"], abort=abort,
        env_load=current_load_estimate(plant.model), hull=_contact_outline(plant.model), turn=u["turn"])


def _contact_outline(plant):
    """The body-frame hull outline the quay acts on (``quay.model = "hull"``), or None (the contact
    is at the reference point, thesis 5.1.4): the supervisor then measures its distances from it."""
    quay = getattr(plant, "quay", None)
    if getattr(quay, "model", None) != "hull":
        return None
    from .vessel import outline
    return [tuple(p) for p in outline(quay.vessel)[:-1]]


def current_load_estimate(plant):
    """``env_load(ul)`` for the controller: the current's load on the vessel (body frame), or None.

    The plant's constant current (``current.speed``, ``current.direction_to``) acts through the
    damping on the relative velocity (docking/plant.py): the load is
    ``D(nu) nu - D(nu_r) nu_r``, ``nu_r = nu - R^T v_c``. The controller is given the current
    itself (as the thesis's feed-forward is given the true wind load, section 5.1.4) and the
    vessel's damping model, and evaluates the same expression (:func:`docking.wind.current_load`)
    on the velocity it measures.
    """
    cur = getattr(plant, "current", (0.0, 0.0))
    if cur == (0.0, 0.0):
        return None
    from .supervisor import CTRL_INPUT
    from .wind import current_load
    hydro = plant.quay.vd.hydro  # the damping D(nu) nu of the vessel dynamics the plant and its quay share
    i_u, i_v, i_r, i_psi = (CTRL_INPUT.index(k) for k in ("u_b", "v_b", "r_b", "psi"))

    def env_load(ul):
        return current_load(hydro, ul[i_u], ul[i_v], ul[i_r], ul[i_psi], *cur)
    return env_load


def thesis_controller(config, plant):
    """Factory of the thesis controller (registered as ``"thesis"``): ``(subsystem, x0)``."""
    ctrl = thesis_docking_controller(config, plant)
    sub = HybridSubsystem(ctrl.flow, ctrl.jump, jump_set=ctrl.jump_set(), output=ctrl.output,
                          state_dim=len(ctrl.state_names), input_dim=len(ctrl.input_names), output_dim=3,
                          state_names=ctrl.state_names, input_names=ctrl.input_names,
                          output_names=("X_c", "Y_c", "N_c"), name="ctrl", feedthrough=True, lists=True)
    sub.model = ctrl
    return sub, ctrl.initial_state(plant.pose0)


def _thesis_modes(config):
    return get_method(config["unberthing"]["method"]).mode_names()


class _ThesisController(_platform.Controller):
    """The thesis controller's spec: its phases depend on the unberthing method."""

    def phase_numbers(self, config):
        method = get_method(config["unberthing"]["method"])
        modes = method.mode_names()
        out = {"berthed": 2, "departed": 3}
        if method.handover:
            out["handover"] = modes.index("DP after hand-over") + 1 if "DP after hand-over" in modes else 4
        out["aborted"] = len(modes)          # the abort mode is always the last
        return out


#: The thesis controller: DP -> berthing -> unberthing (UNB1/UNB2) -> DP, modes by method.
THESIS = _ThesisController(thesis_controller, modes=_thesis_modes, mode_state="sup",
                           reference=("Nd", "Ed", "psid"), name="thesis",
                           description="Steinsvik (2019): DP, berthing/quayside, UNB1 or UNB2, hand-over")
_registry.CONTROLLERS.register("thesis", THESIS)


class _OtherController:
    """``ClosedLoop.controller`` of a controller without a model object: its subsystem, and a clear
    error for tools that need the thesis controller's parameters."""

    def __init__(self, name, subsystem):
        self.name = name
        self.subsystem = subsystem

    def __getattr__(self, attr):
        if attr.startswith("__"):
            raise AttributeError(attr)
        raise AttributeError(
            f"controller {self.name!r} is not the thesis controller and has no {attr!r}: this needs the "
            f"thesis controller's parameters (e.g. the quasi-static envelope: pass quasi=False to "
            f"docking.envelope.envelope for another controller)")


# ------------------------------------------------------------------------------------------
# assembly
# ------------------------------------------------------------------------------------------
def build(config, controller=None):
    """Build the closed loop of a resolved scenario (see :func:`docking.scenario.load`).

    Parameters
    ----------
    config : dict
        A resolved scenario.
    controller : str, docking.platform.Controller or callable, optional
        Overrides ``control.controller`` (a registered name, ``"module:attribute"``, a
        :class:`~docking.platform.Controller` or a factory).
    """
    spec = _platform.get_controller(config["control"].get("controller", "thesis")
                                    if controller is None else controller)
    plant_sub = spec.make_plant(config) if spec.make_plant is not None else make_plant(config)
    plant = plant_sub.model
    phys = plant_sub.physical
    ctrl_sub, x_ctrl = spec.build(phys, plant_sub)
    name = ctrl_sub.name

    subsystems = [plant_sub, ctrl_sub]
    connections = {"plant.u": f"{name}.y"}
    init = {"plant": plant_sub.x0, name: x_ctrl}
    estimated = {}
    if phys["control"]["observer"]:
        from .estimation import observer_subsystems
        lam = float(config["scale"])
        extra, conn, x_extra = observer_subsystems(plant.vessel, lam, plant_sub.pose0, plant_sub.velocity0,
                                                   seed=phys["wind"]["seed"],
                                                   duration=phys["sim"]["t_end"] * 1.05,
                                                   model_scale=_registry.VESSELS.get(config["vessel"]["preset"]).scale)
        subsystems.extend(extra)
        connections.update(conn)
        init.update(x_extra)
        estimated = ESTIMATED
    for sig in ctrl_sub.input_names:
        if sig in estimated:
            connections[f"{name}.{sig}"] = f"observer.{estimated[sig]}"
        elif sig in PLANT_OUTPUT.names:
            connections[f"{name}.{sig}"] = f"plant.{sig}"
        else:
            raise ValueError(f"controller {spec.name!r}: input {sig!r} is not a plant signal; plant signals "
                             f"are {', '.join(PLANT_OUTPUT.names)} (docking.layout.PLANT_OUTPUT)")
    # the blocks are written on floats: lists in the solver's hot path halve the cost of a call
    system = connect(subsystems, connections, name=f"docking[{config['name']}]", signals="list")
    x0 = system.initial_state(**init)
    model = getattr(ctrl_sub, "model", None)
    if model is None:
        model = _OtherController(spec.name, ctrl_sub)
    return ClosedLoop(config, phys, system, x0, plant, model, plant.walls, plant.vessel, spec=spec,
                      ctrl_name=name, ctrl_sub=ctrl_sub, plant_subsystem=plant_sub)


# the thesis's layout for tools that read controller states by name
CTRL_STATE_LAYOUT = CTRL_LAYOUT
