"""Plug-in controllers: what a controller is, how it is registered and found.

A controller is a *factory* ``(config, plant) -> hybrid.composite.HybridSubsystem``:

``config``
    the resolved scenario with its Froude ``scale`` applied (:func:`docking.scenario.scaled`):
    SI units, angles in degrees as in scenario files.
``plant``
    the plant subsystem of :func:`docking.make_plant` (``plant.model.vessel``,
    ``plant.model.thrusters``, ``plant.model.walls``, ``plant.pose0``, ...).

The subsystem it returns has inputs named after plant signals (a subset of
:data:`docking.layout.PLANT_OUTPUT`: ``N, E, psi, u_b, v_b, r_b, t, Xw, Yw, Nw, tau_X, tau_Y,
tau_N``; with ``control.observer = true`` the pose and velocity come from the observer's
estimates) and 3 outputs, the commanded generalised force ``X_c, Y_c, N_c`` (N, N, N m, body
frame). The factory may return ``(subsystem, x0)`` to give the controller's initial state
(default: zeros).

A :class:`Controller` wraps the factory with what the platform needs to know about it:

``modes``
    mode names (a tuple, or a callable ``config -> tuple``), shown in plots, in
    ``RunResult.modes`` and in ``docking run``'s output;
``mode_state``
    the controller state that holds the current mode as a number ``1 .. len(modes)`` (None:
    one mode);
``phases``
    which of its modes are the thesis's phases the success criteria need:
    ``{"berthed": mode, "departed": mode, "handover": mode, "aborted": mode}`` (any subset; a criterion whose
    phase is not declared is skipped, with the reason in ``RunResult.skipped_criteria``);
``reference``
    three controller state names holding a reference pose ``(N_d, E_d, psi_d)`` for the plots
    (None: no reference drawn).

Optional hooks, for a controller whose mission is not the thesis's single docking (the ferry,
:mod:`docking.ferry`); each defaults to the platform's own:

``make_plant``
    ``config -> plant subsystem``, built with :func:`docking.make_plant` (e.g. on walls of its
    own, ``make_plant(config, walls=...)``); its ``physical`` config is what the run uses
    (``physical["sim"]["t_end"]`` is the run's end). Default ``make_plant(config)``.
``judge``
    ``(loop, solution, signals) -> dict`` with ``metrics``, ``success``, ``failed_criterion``,
    ``failure`` and optionally ``extra`` (more keys of the ``--json`` object), ``report`` (lines
    that ``docking run`` prints) and ``details`` (any object, ``RunResult.details``). Default
    :func:`docking.metrics.compute` and :func:`docking.metrics.evaluate`.
``plot``, ``animate``
    ``RunResult -> Figure`` and ``(RunResult, path)``: what ``docking run --plot`` and
    ``--animate`` draw. Default :func:`docking.plots.plot_overview`, :func:`docking.plots.animate`.

Register with :func:`register_controller` (or the entry-point group ``docking.controllers``)
and pick by name with ``control.controller`` or ``docking.run(..., controller=...)``. A name of
the form ``"package.module:attribute"`` is imported on use: that is how worker processes of a
campaign or an envelope, which do not see registrations made in the parent process, find an
outside controller.
"""

from __future__ import annotations

import dataclasses
import inspect
from typing import Callable, Mapping, Optional

import numpy as np

from hybrid.composite import HybridSubsystem

from . import registry as _registry
from .errors import ConfigError

__all__ = ["Controller", "register_controller", "get_controller", "controller_names", "PHASES"]

#: The phases of a docking mission the thesis's metrics and criteria refer to.
PHASES = ("berthed", "departed", "handover", "aborted")


@dataclasses.dataclass(frozen=True)
class Controller:
    """A controller factory and its declared modes (see the module docstring)."""

    factory: Callable
    modes: object = ("control",)
    mode_state: Optional[str] = None
    phases: Mapping = dataclasses.field(default_factory=dict)
    reference: Optional[tuple] = None
    name: str = ""
    description: str = ""
    make_plant: Optional[Callable] = None
    judge: Optional[Callable] = None
    plot: Optional[Callable] = None
    animate: Optional[Callable] = None

    def __post_init__(self):
        if not callable(self.factory):
            raise TypeError(f"a controller factory must be callable (config, plant) -> HybridSubsystem, "
                            f"got {self.factory!r}")
        bad = set(self.phases) - set(PHASES)
        if bad:
            raise ValueError(f"controller {self.name!r}: unknown phases {sorted(bad)}; phases are {PHASES}")
        if not callable(self.modes):
            self._check_modes(tuple(self.modes))
        object.__setattr__(self, "phases", dict(self.phases))
        if self.reference is not None and len(tuple(self.reference)) != 3:
            raise ValueError(f"controller {self.name!r}: reference names 3 states (N_d, E_d, psi_d), "
                             f"got {self.reference!r}")

    def _check_modes(self, modes):
        if not modes or not all(isinstance(m, str) and m for m in modes) or len(set(modes)) != len(modes):
            raise ValueError(f"controller {self.name!r}: modes must be distinct non-empty names, got {modes!r}")
        missing = [m for m in self.phases.values() if m not in modes]
        if missing:
            raise ValueError(f"controller {self.name!r}: phases name modes {missing} not in {modes}")
        return modes

    def mode_names(self, config):
        """The mode names for one scenario."""
        modes = self.modes(config) if callable(self.modes) else self.modes
        return self._check_modes(tuple(modes))

    def phase_numbers(self, config):
        """``{phase: mode number (1-based)}`` for the declared phases."""
        modes = self.mode_names(config)
        out = {}
        for phase, mode in self.phases.items():
            out[phase] = modes.index(mode) + 1
        return out

    def build(self, config, plant):
        """Call the factory; returns ``(subsystem, x0)`` after checking the subsystem's ports."""
        out = self.factory(config, plant)
        x0 = None
        if isinstance(out, tuple) and len(out) == 2:
            out, x0 = out
        who = f"controller {self.name or getattr(self.factory, '__name__', '?')!r}"
        if not isinstance(out, HybridSubsystem):
            raise ConfigError("control.controller", f"{who}: the factory must return a "
                              f"hybrid.composite.HybridSubsystem (or (subsystem, x0)), got {type(out).__name__}")
        if out.output_dim != 3:
            raise ConfigError("control.controller", f"{who}: the output must be the commanded force "
                              f"(X_c, Y_c, N_c), 3 values; got {out.output_dim}")
        if out.name == plant.name:
            raise ValueError(f"{who}: the subsystem may not be named {plant.name!r} (the plant's name)")
        if self.mode_state is not None and self.mode_state not in out.state_names:
            raise ValueError(f"{who}: mode_state {self.mode_state!r} is not one of its states "
                             f"{out.state_names}")
        for r in self.reference or ():
            if r not in out.state_names:
                raise ValueError(f"{who}: reference state {r!r} is not one of its states {out.state_names}")
        x0 = np.zeros(out.state_dim) if x0 is None else np.asarray(x0, dtype=float)
        if x0.shape != (out.state_dim,):
            raise ValueError(f"{who}: x0 has shape {x0.shape}, the subsystem has {out.state_dim} states")
        return out, x0


def _label(factory):
    mod, qual = getattr(factory, "__module__", None), getattr(factory, "__qualname__", None)
    return f"{mod}:{qual}" if mod and qual else repr(factory)


def _check_factory(obj, ref):
    """ConfigError naming ``control.controller`` if what ``ref`` names cannot be a factory
    ``(config, plant) -> HybridSubsystem``: not callable, a class that is not a HybridSubsystem,
    or a function that does not take two positional arguments."""
    why = None
    if not callable(obj):
        why = f"a {type(obj).__name__}, not callable"
    elif isinstance(obj, type):
        if not issubclass(obj, HybridSubsystem):
            why = f"the class {obj.__name__}, not a HybridSubsystem"
    else:
        try:
            inspect.signature(obj).bind(None, None)
        except TypeError:
            why = f"a callable that does not take (config, plant): {obj.__name__}{inspect.signature(obj)}"
        except ValueError:                               # no signature to read (some builtins): try it
            pass
    if why is not None:
        raise ConfigError("control.controller", f"{ref!r} is {why}; a controller is a docking.Controller "
                                                f"or a factory (config, plant) -> HybridSubsystem")


def _as_controller(obj, name=""):
    if isinstance(obj, Controller):
        if obj.name and not name:
            return obj
        return dataclasses.replace(obj, name=name or _label(obj.factory))
    if callable(obj):
        name = name or _label(obj)
        return Controller(obj, modes=getattr(obj, "modes", ("control",)),
                          mode_state=getattr(obj, "mode_state", None), phases=getattr(obj, "phases", {}),
                          reference=getattr(obj, "reference", None), name=name)
    raise TypeError(f"a controller is a docking.Controller or a factory (config, plant) -> HybridSubsystem, "
                    f"got {obj!r}")


def register_controller(name, factory, *, modes=None, mode_state=None, phases=None, reference=None,
                        description="", replace=False):
    """Register a controller under ``name`` (a scenario picks it with ``control.controller = name``).

    Parameters
    ----------
    name : str
        Letters, digits, ``_`` or ``-``.
    factory : callable or Controller
        ``(config, plant) -> HybridSubsystem`` (or ``(subsystem, x0)``), or a :class:`Controller`.
    modes, mode_state, phases, reference
        See :class:`Controller`; only with a plain factory.
    replace : bool
        Overwrite an existing registration.

    Returns
    -------
    Controller
    """
    if isinstance(factory, Controller):
        if any(v is not None for v in (modes, mode_state, phases, reference)):
            raise TypeError("give modes/mode_state/phases/reference in the Controller, not to register_controller")
        ctrl = dataclasses.replace(factory, name=name)
    else:
        kw = {k: v for k, v in dict(modes=modes, mode_state=mode_state, phases=phases,
                                    reference=reference).items() if v is not None}
        ctrl = dataclasses.replace(_as_controller(factory, name), description=description, **kw)
    return _registry.CONTROLLERS.register(name, ctrl, replace=replace)


def controller_names():
    """The registered controller names (``control.controller`` choices besides ``module:attr``)."""
    return _registry.CONTROLLERS.names()


is_reference = _registry.is_reference


def get_controller(name_or_factory):
    """The :class:`Controller` for a registered name, a ``"module:attribute"`` string, a
    :class:`Controller` or a plain factory.

    Raises
    ------
    docking.errors.ConfigError
        Naming ``control.controller`` for an unknown name or a reference that cannot be imported.
    """
    x = name_or_factory
    if isinstance(x, str):
        if is_reference(x):
            obj = _registry.import_reference(x, "control.controller")
            if not isinstance(obj, Controller):
                _check_factory(obj, x)
            return _as_controller(obj, x)
        if x not in _registry.CONTROLLERS:
            raise ConfigError("control.controller", f"must be one of {', '.join(controller_names())} or a "
                              f"'package.module:attribute' reference, got {x!r}")
        return _as_controller(_registry.CONTROLLERS.get(x), x)
    return _as_controller(x)
