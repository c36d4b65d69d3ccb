"""One call from a scenario to a result: ``docking.run`` (this module's :func:`run`).

>>> import docking
>>> res = docking.run("s1_unb1_reset05", overrides={"sim.t_end": 300})   # doctest: +SKIP
>>> res.success, res.metrics["berthing_time"]                           # doctest: +SKIP

Any registered controller runs the same way (``controller="name"``, a
``"package.module:attribute"`` reference, a :class:`docking.Controller` or a factory).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from . import closed_loop, metrics, platform, scenario

__all__ = ["RunResult", "run", "run_json"]


@dataclass
class RunResult:
    """A finished run: configuration, solution, signals, metrics and verdict.

    Attributes
    ----------
    scenario : str
    config : dict
        The resolved scenario (``config["control"]["controller"]`` names the controller).
    loop : docking.closed_loop.ClosedLoop
    solution : hybrid.solution.HybridSolution
    metrics : dict
        :func:`docking.metrics.compute` (SI; None where the run never got there).
    success, failed_criterion, failure
        :func:`docking.metrics.evaluate` (or the controller's ``judge``, :mod:`docking.platform`).
    wall_time_s : float
    extra : dict
        More keys of :meth:`to_json` from the controller's ``judge`` (the ferry: ``dockings``,
        ``legs``, ``schedule_kept``, ...); empty for the thesis controller.
    report : list of str
        Lines ``docking run`` prints after the metrics (from the controller's ``judge``).
    details : object
        The controller's own evaluation (the ferry: :class:`docking.ferry.FerryReport`), or None.
    """

    scenario: str
    config: dict
    loop: object
    solution: object
    metrics: dict
    success: bool
    failed_criterion: str | None
    failure: str | None
    wall_time_s: float
    _signals: dict | None = field(default=None, repr=False)
    extra: dict = field(default_factory=dict, repr=False)
    report: list = field(default_factory=list, repr=False)
    details: object = field(default=None, repr=False)

    @property
    def signals(self):
        """Arrays over the solution's samples (:meth:`docking.closed_loop.ClosedLoop.signals`)."""
        if self._signals is None:
            self._signals = self.loop.signals(self.solution)
        return self._signals

    @property
    def mode_names(self):
        """The controller's mode names; mode number ``k`` (``sup``) is ``mode_names[k - 1]``."""
        return tuple(getattr(self.loop, "mode_names", ()))

    def mode_name(self, number):
        """The name of mode ``number`` (1-based; ``"mode <n>"`` if the controller names fewer)."""
        names = self.mode_names
        return names[number - 1] if 1 <= number <= len(names) else f"mode {number}"

    @property
    def modes(self):
        """``[{"sup": 1, "name": "DP", "t": 0.0}, ...]``: each mode (number and name) and when it began."""
        S = self.signals
        ks = [0] + list(np.flatnonzero(np.diff(S["sup"]) != 0) + 1)
        return [{"sup": int(S["sup"][k]), "name": self.mode_name(int(S["sup"][k])), "t": float(S["t"][k])}
                for k in ks]

    @property
    def skipped_criteria(self):
        """``{criterion: reason}``: success criteria not applied (the controller lacks the phase)."""
        return dict(self.metrics.get("_skipped", {}))

    def to_json(self):
        """The CLI's ``--json`` object (docs/design.md §6)."""
        return {
            "scenario": self.scenario,
            "success": bool(self.success),
            "termination": str(self.solution.termination),
            "failure": self.failure,
            "failed_criterion": self.failed_criterion,
            "modes": self.modes,
            "jumps": int(self.solution.jump_count),
            "metrics": {k: _jsonable(v) for k, v in self.metrics.items() if not k.startswith("_")},
            "wall_time_s": round(self.wall_time_s, 4),
            "config": self.config,
            **({"skipped_criteria": self.skipped_criteria} if self.skipped_criteria else {}),
            **self.extra,
        }


def _jsonable(v):
    if v is None or isinstance(v, (bool, str)):
        return v
    if isinstance(v, (int, np.integer)):
        return int(v)
    v = float(v)
    return v if math.isfinite(v) else None


def run(scenario_name, overrides=None, *, controller=None, stop_when=None, **solve_options):
    """Load, build, solve and judge one scenario.

    Parameters
    ----------
    scenario_name : str, path or dict
        A shipped scenario name (``docking list``), a TOML file, or a raw scenario dict.
    overrides : dict, optional
        ``{dotted key: value}``; string values are parsed like ``--set``.
    controller : str, docking.Controller or callable, optional
        The controller (overrides ``control.controller``): a registered name, a
        ``"package.module:attribute"`` reference, a :class:`docking.Controller` or a factory
        ``(config, plant) -> HybridSubsystem``.
    stop_when : None, "settled", or ("settled", judged)
        None (default): simulate to ``sim.t_end``. ``"settled"``: stop once the verdict of the
        success criteria can no longer change (:mod:`docking.settle`; the solution then ends with
        ``STOPPED`` and is judged as if it had gone on normally; metrics of the run's end are
        those of the stopped run). ``("settled", judged)``: the same for a verdict that counts
        only the criteria in ``judged`` (an envelope operation's).
    **solve_options
        Passed to :func:`hybrid.solve` (override the scenario's ``sim`` table).

    Returns
    -------
    RunResult

    Raises
    ------
    docking.errors.ConfigError
        For a bad scenario, key or value.
    """
    overrides = scenario.check_overrides(overrides)
    spec = None
    if isinstance(controller, str):
        overrides["control.controller"] = controller
    elif controller is not None:
        spec = platform.get_controller(controller)
    cfg = scenario.load(scenario_name, overrides)
    if spec is not None:
        cfg["control"]["controller"] = spec.name or "<factory>"
    judged = _stop_rule(stop_when)
    t0 = time.perf_counter()
    loop = closed_loop.build(cfg, spec)
    if stop_when is not None and "stop" not in solve_options:
        from .settle import settled_stop
        rule = settled_stop(loop, judged)
        if rule is not None:
            solve_options = {**solve_options, "stop": rule}
    sol = loop.solve(**solve_options)
    S = loop.signals(sol)
    judge = getattr(loop.controller_spec, "judge", None)
    if judge is None:
        m = metrics.compute(loop, sol, S)
        if stop_when is not None:
            from .settle import judged_solution
            sol_judged = judged_solution(sol)
        else:
            sol_judged = sol
        ok, crit, why = metrics.evaluate(loop, sol_judged, m, S)
        extra, report, details = {}, [], None
    else:
        v = judge(loop, sol, S)
        m, ok, crit, why = v["metrics"], bool(v["success"]), v.get("failed_criterion"), v.get("failure")
        extra, report, details = dict(v.get("extra") or {}), list(v.get("report") or ()), v.get("details")
    wall = time.perf_counter() - t0
    return RunResult(cfg["name"], cfg, loop, sol, m, ok, crit, why, wall, S, extra, report, details)


def _stop_rule(stop_when):
    """The judged criteria of a ``stop_when`` value (None: all), or a ConfigError naming it."""
    from .errors import ConfigError
    if stop_when is None or stop_when == "settled":
        return None
    if isinstance(stop_when, (tuple, list)) and len(stop_when) == 2 and stop_when[0] == "settled":
        from .settle import CRITERIA
        judged = tuple(stop_when[1])
        bad = [c for c in judged if c not in CRITERIA]
        if bad:
            raise ConfigError("stop_when", f"judged criteria must be among {', '.join(CRITERIA)}, got {bad}")
        return judged
    raise ConfigError("stop_when", f'must be None, "settled" or ("settled", judged criteria), got {stop_when!r}')


def run_json(scenario_name, overrides=None, *, stop_when=None):
    """:func:`run` returning only the JSON-able dict: the campaign's run function.

    The controller is the scenario's ``control.controller`` (set it in ``overrides``); in spawned
    worker processes use a ``"package.module:attribute"`` reference for an outside controller.
    ``stop_when`` as in :func:`run` (the envelope passes its operation's judged criteria).
    """
    return run(scenario_name, overrides, stop_when=stop_when).to_json()
