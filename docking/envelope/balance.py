"""Quasi-static envelope: force balances at the berth (the DNV-ST-0111 Level-1 idea)."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError
from .methods import _parse_speeds, parse_directions, parse_methods
from .operations import _operation, operation_overrides


def _rot(psi):
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s], [s, c]])


class _Balance:
    """The force balance of one method at the berth, built from the scenario's closed loop."""

    def __init__(self, base, overrides):
        from .. import closed_loop, scenario
        cfg = scenario.load(base, overrides)
        loop = closed_loop.build(cfg)
        self.cfg = cfg
        self.phys = loop.physical
        self.sqrt_lam = math.sqrt(cfg["scale"])          # written wind.speed -> physical speed
        ctrl = loop.controller
        from ..supervisor import DockingController
        if not isinstance(ctrl, DockingController):
            raise ConfigError("quasi", f"the quasi-static balance is the thesis controller's; this envelope's "
                                       f"controller is {cfg['control']['controller']!r}: pass quasi=False (--no-quasi)")
        self.windage = loop.plant.windage
        self.tmax = np.array(loop.plant._tmax, float)
        self.psi = ctrl.berth[2]
        self.R = _rot(self.psi)
        self.normals = np.array([[math.cos(w.beta), math.sin(w.beta)] for w in loop.walls])
        self.points = np.array([w.point for w in loop.walls], float)
        self.berth = np.array(ctrl.berth[:2], float)
        # the bias per wall (a float for all, or one per wall: docking.controllers.thesis_bias)
        self.b = np.broadcast_to(np.asarray(ctrl.berthing.b_max, float), (len(loop.walls),))
        self.hold = getattr(ctrl, "hold", False)
        Kp = np.array(ctrl.gains.Kp, float)[:2, :2]
        self.K_ned = self.R @ Kp @ self.R.T
        self.kp_min = ctrl.kp_min
        self.method = ctrl.method
        self.switch = ctrl.switch
        self.reset = ctrl.reset_distance
        self.adaptive = ctrl.adaptive_reset
        self.ff = ctrl.ff.enabled
        self.acc = ctrl.ff.accuracy
        # wall reactions: lam = pinv(normals^T) f  (exact for one wall or two independent walls)
        self.react = np.linalg.pinv(self.normals.T)

    def unit_load(self, direction_from):
        """Wind load at 1 m/s (physical), vessel at rest at the berth heading: NED (fN, fE), body (X, Y, N)."""
        from ..wind import wind_load
        beta_w = math.radians(direction_from + 180.0)
        X, Y, N = wind_load(1.0, beta_w, self.psi, 0.0, 0.0, self.windage)
        return self.R @ np.array([X, Y]), np.array([X, Y, N])

    def _dp_ok(self, V2, fb):
        over = np.abs(V2 * fb) > self.tmax
        if over.any():
            k = int(np.argmax(np.abs(V2 * fb) / self.tmax))
            return False, f"dp_capacity:{('surge', 'sway', 'yaw')[k]}"
        return True, None

    def ok(self, operation, V, direction_from):
        """``(ok, limit)`` at physical speed V: limit names the first balance that fails."""
        fn, fb = self.unit_load(direction_from)
        V2 = V * V
        F = V2 * fn
        if operation == "holding":
            cmd = self.b @ self.normals
            if self.hold:
                # the supervisor's holding term: -F without the components pushing onto a wall
                h = -F.copy()
                for nrm in self.normals:
                    k = h @ nrm
                    if k < 0.0:
                        h = h - k * nrm
                cmd = cmd + h
                if (np.abs(self.R.T @ cmd) > self.tmax[:2] * (1 + 1e-9)).any():
                    return False, "hold_thrust_limit"
            lam = self.react @ (cmd + F)
            if (lam < -1e-12).any():
                return False, f"bias_vs_offshore_wind:wall{int(np.argmin(lam))}"
            if abs(V2 * fb[2]) > self.tmax[2]:
                return False, "dp_capacity:yaw"
            return True, None
        if operation == "berthing":
            return self._dp_ok(V2, fb)
        # unberthing (and mission: unberthing's balance, plus holding's)
        if operation == "mission":
            ok, why = self.ok("holding", V, direction_from)
            if not ok:
                return ok, why
        if self.method not in ("UNB1", "UNB2"):
            raise ConfigError("quasi", f"the quasi-static balance knows the unberthing methods UNB1 and UNB2, "
                                       f"not {self.method!r}: pass quasi=False (--no-quasi)")
        if self.method == "UNB1":
            if self.adaptive:
                d0 = 0.1 if self.reset is None else self.reset
                d = d0 + np.maximum(0.0, self.normals @ F) / self.kp_min
            else:
                d = np.full(len(self.normals), 0.0 if self.reset is None else self.reset)
            # reset target: d_i from every wall (least squares, as the supervisor does)
            rhs = -d - np.einsum("ij,ij->i", self.berth - self.points, self.normals)
            delta = np.linalg.pinv(self.normals) @ rhs
            cmd = self.K_ned @ delta                         # P-action of the reset step, NED
            cmd_b = self.R.T @ cmd
            if (np.abs(cmd_b) > self.tmax[:2]).any():
                return False, "thrust_saturation"
            lam = self.react @ (cmd + F)
            if not (lam < 0).all():
                return False, f"pull_vs_onshore_wind:wall{int(np.argmax(lam))}"
            return self._dp_ok(V2, fb)
        # UNB2: -tau_b (+ feed-forward of the wind change since arrival: the wind starts after it)
        cmd = -(self.b @ self.normals)
        if self.ff:
            cmd = cmd - self.acc * F
        cmd_b = np.clip(self.R.T @ cmd, -self.tmax[:2], self.tmax[:2])
        lam = self.react @ (self.R @ cmd_b + F)
        leaving = lam < 0
        if self.switch == "SW2" and not leaving.all():
            return False, f"reverse_bias_vs_onshore_wind:wall{int(np.argmax(lam))}"
        if self.switch == "SW1" and not leaving.any():
            return False, "reverse_bias_vs_onshore_wind:all_walls"
        return self._dp_ok(V2, fb)


def quasi_static(base, directions_deg, methods, operation="unberthing", speeds=(0.0, 6.0), *,
                 fixed=None, resolution=1e-4, span=3.0):
    """Quasi-static envelope: per method and direction, the largest ``wind.speed`` whose wind
    load the available force balances (see docs/envelopes.md for each balance).

    Loads scale with U^2 (vessel at rest, berth heading), so every balance is a closed form in
    U^2 except thrust saturation and the adaptive reset; we find the first failing speed by a
    scan (step ``hi/400``) from ``lo`` up to ``span * hi`` and bisect it to ``resolution``.

    Returns ``{label: [(speed, limit), ...]}`` per direction: ``speed`` in the scenario's
    written units, ``limit`` the failing balance (None: holds up to ``span * hi``; then
    ``speed = span * hi``).
    """
    op = _operation(operation).name
    lo, hi = _parse_speeds(speeds)
    directions = parse_directions(directions_deg)
    meths = parse_methods(methods)
    defaults, forced = operation_overrides(op, base)
    out = {}
    for m in meths:
        bal = _Balance(base, {**defaults, **(fixed or {}), **m.overrides, **forced})
        rows = []
        for d in directions:
            ok = lambda U: bal.ok(op, U * bal.sqrt_lam, d)          # noqa: E731
            top = span * hi
            grid = np.linspace(lo, top, int(round(400 * span)) + 1)
            good, bad, why = None, None, None
            for U in grid:
                r, w = ok(float(U))
                if r:
                    good = float(U)
                else:
                    bad, why = float(U), w
                    break
            if bad is None:
                rows.append((top, None))
                continue
            if good is None:
                rows.append((lo, why))
                continue
            a, b = good, bad
            while b - a > resolution:
                c = 0.5 * (a + b)
                r, w = ok(c)
                if r:
                    a = c
                else:
                    b, why = c, w
            rows.append((a, why))
        out[m.label] = rows
    return out


