"""The hybrid system data (C, f, D, g) of Goebel, Sanfelice and Teel.

    x' = f(x)    for x in C        (flow)
    x+ = g(x)    for x in D        (jump)

References
----------
R. Goebel, R. G. Sanfelice, A. R. Teel, *Hybrid Dynamical Systems: Modeling,
Stability, and Robustness*, Princeton University Press, 2012.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from .sets import DEFAULT_TOL, as_set, everywhere, nowhere, normalize_callable

__all__ = ["HybridSystem", "check_functions"]


class HybridSystem:
    """A hybrid system ``H = (C, f, D, g)``.

    Parameters
    ----------
    flow_map : callable
        ``f(x)``, ``f(x, t)`` or ``f(x, t, j)`` returning ``dx/dt`` (array of
        the state's shape).
    jump_map : callable
        ``g(x)``, ``g(x, t)`` or ``g(x, t, j)`` returning the state after a jump.
    flow_set : hybrid.sets.Set, optional
        C; default :data:`hybrid.sets.everywhere`.
    jump_set : hybrid.sets.Set, optional
        D; default :data:`hybrid.sets.nowhere`.
    state_names : sequence of str, optional
        One name per state component (used by plots and :meth:`index`).
    dimension : int, optional
        The state dimension; inferred from ``state_names`` if given.
        ``solve`` checks ``x0``, ``f(x0)`` and (at the first jump) ``g(x)``
        against it.
    name : str, optional
    state_units : sequence of str, optional
        One unit per state component (e.g. ``("m", "m/s")``); plots put them on their axes.
    time_unit : str, optional
        The unit of t (default ``"s"`` on plots only when ``state_units`` is given).

    Examples
    --------
    >>> import numpy as np
    >>> from hybrid import HybridSystem, solve
    >>> from hybrid.sets import Sublevel
    >>> ball = HybridSystem(
    ...     flow_map=lambda x: np.array([x[1], -9.81]),
    ...     jump_map=lambda x: np.array([0.0, -0.8 * x[1]]),
    ...     flow_set=Sublevel(lambda x: -x[0]),                       # height >= 0
    ...     jump_set=Sublevel(lambda x: x[0]) & Sublevel(lambda x: x[1]),  # at the ground, falling
    ...     state_names=("height", "velocity"))
    >>> sol = solve(ball, [1.0, 0.0], (0.0, 2.0), j_max=5)
    >>> round(float(sol.jump_times[0]), 6)   # sqrt(2 h0 / g)
    0.451524
    """

    def __init__(self, flow_map, jump_map, flow_set=everywhere, jump_set=nowhere, *,
                 state_names=None, dimension=None, name=None, state_units=None, time_unit=None):
        self.flow_map = flow_map
        self.jump_map = jump_map
        self._f = normalize_callable(flow_map, "flow_map")
        self._g = normalize_callable(jump_map, "jump_map")
        self.flow_set = as_set(flow_set, "flow_set")
        self.jump_set = as_set(jump_set, "jump_set")
        if state_names is not None:
            state_names = tuple(str(s) for s in state_names)
            if len(set(state_names)) != len(state_names):
                raise ValueError(f"state_names must be unique, got {state_names}")
            if dimension is not None and int(dimension) != len(state_names):
                raise ValueError(f"dimension={dimension} but {len(state_names)} state_names were given")
            dimension = len(state_names)
        if dimension is not None:
            if int(dimension) != dimension or dimension < 1:
                raise ValueError(f"dimension must be a positive integer, got {dimension!r}")
            dimension = int(dimension)
        if state_units is not None:
            state_units = tuple(str(u) for u in state_units)
            if dimension is not None and len(state_units) != dimension:
                raise ValueError(f"state_units has {len(state_units)} entries but the dimension is {dimension}")
        self.state_names = state_names
        self.dimension = dimension
        self.state_units = state_units
        self.time_unit = None if time_unit is None else str(time_unit)
        self.name = name or "HybridSystem"

    # -- evaluation ------------------------------------------------------------------
    def flow(self, x, t=0.0, j=0):
        """f(x, t, j) as a float array."""
        return np.asarray(self._f(np.asarray(x, dtype=float), t, j), dtype=float)

    def jump(self, x, t=0.0, j=0):
        """g(x, t, j) as a float array."""
        return np.asarray(self._g(np.asarray(x, dtype=float), t, j), dtype=float)

    def in_flow_set(self, x, t=0.0, j=0, tol=None):
        """True if x is in C (guard <= tol)."""
        return self.flow_set.contains(np.asarray(x, float), t, j, **({} if tol is None else {"tol": tol}))

    def in_jump_set(self, x, t=0.0, j=0, tol=None):
        """True if x is in D (guard <= tol)."""
        return self.jump_set.contains(np.asarray(x, float), t, j, **({} if tol is None else {"tol": tol}))

    def jump_label(self, x, t=0.0, j=0, tol=DEFAULT_TOL):
        """Which part of D a jump from ``x`` was for: the names of D's atoms satisfied at ``x``.

        The solver records one label per jump in ``HybridSolution.jump_labels``;
        :class:`hybrid.composite.CompositeSystem` overrides it with the names of
        the subsystems that jump.
        """
        x = np.asarray(x, dtype=float)
        names = [a.name for a in self.jump_set.atoms() if float(a.guard()(x, t, j)) <= tol]
        return " & ".join(names)

    def index(self, name):
        """Position of the state called ``name``."""
        if self.state_names is None:
            raise KeyError(f"{self.name} has no state_names")
        try:
            return self.state_names.index(name)
        except ValueError:
            raise KeyError(f"no state {name!r}; states are {', '.join(self.state_names)}") from None

    def check_state(self, x0, what="x0"):
        """Validate an initial state against the system's dimension; return it as a float array."""
        if x0 is None:                      # np.array(None, float) is nan: say what is wrong
            raise ValueError(f"{what} must be a sequence of numbers, got None")
        try:
            x = np.array(x0, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{what} must be a sequence of numbers, got {x0!r}") from None
        if x.ndim == 0:
            x = x.reshape(1)
        if x.ndim != 1:
            raise ValueError(f"{what} must be one-dimensional, got shape {x.shape}")
        if self.dimension is not None and x.size != self.dimension:
            raise ValueError(f"{what} has {x.size} components but {self.name} has dimension {self.dimension}")
        if not np.all(np.isfinite(x)):
            raise ValueError(f"{what} must be finite, got {x}")
        return x

    def __repr__(self):
        dim = self.dimension if self.dimension is not None else "?"
        return f"<{self.name}: dimension {dim}, C={self.flow_set!r}, D={self.jump_set!r}>"


def _real(v):
    if isinstance(v, bool) or isinstance(v, numbers.Real):
        return True
    return isinstance(v, np.ndarray) and v.ndim == 0 and v.dtype.kind in "biuf"


def check_functions(system, x, t=0.0, j=0, *, jump=True, tol=DEFAULT_TOL):
    """Evaluate f, g and every guard of ``system`` at ``(x, t, j)``; raise naming the one that is wrong.

    HyEQ has no counterpart (its solver fails inside ``ode45``); :func:`hybrid.solve`
    runs this on ``x0``.

    Parameters
    ----------
    system : HybridSystem
    x : array_like, shape (n,)
    t : float
    j : int
    jump : bool or None
        Also evaluate the jump map g (None: only if ``x`` is in D).
    tol : float
        Membership tolerance used for ``jump=None``.

    Raises
    ------
    TypeError
        A map returned something that is not an array of numbers, or a guard something that
        is not one real number (an array, None, a string, a bool array...).
    ValueError
        A map returned the wrong shape, or a non-finite value; a guard returned NaN.
    Exception
        An exception raised by the user's function itself, unchanged, with a note naming it.

    Returns
    -------
    dict
        ``{"flow_map": f(x), "jump_map": g(x) or None, "<set>.<atom>": value, ...}``.
    """
    x = np.asarray(x, dtype=float)
    n = x.size
    out = {}

    def call(what, fn):
        try:
            return fn(x, t, j)
        except Exception as exc:  # noqa: BLE001 - the user's exception, with a note
            if hasattr(exc, "add_note"):
                exc.add_note(f"raised by {what} at t={t!r}, j={j}, x={x.tolist()} (hybrid.check_functions)")
            raise

    guards = []
    for which, S in (("flow_set", system.flow_set), ("jump_set", system.jump_set)):
        for atom in S.atoms():
            what = f"{which} guard {atom.name!r}"
            v = call(what, atom.guard())
            if not _real(v):
                raise TypeError(f"the {what} must return one real number; at t={t!r}, j={j}, x={x.tolist()} "
                                f"it returned {type(v).__name__} {v!r:.80}")
            if math.isnan(float(v)):
                raise ValueError(f"the {what} returned NaN at t={t!r}, j={j}, x={x.tolist()}")
            out[f"{which}.{atom.name}"] = float(v)
            guards.append(v)
    for what, fn, want in (("flow_map", system._f, True), ("jump_map", system._g, jump)):
        if want is None:
            want = system.jump_set.constant is not False and system.jump_set.value(x, t, j) <= tol
        if not want:
            out[what] = None
            continue
        v = call(what, fn)
        a = _as_state(v, n, what, t, j, x)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{what} returned a non-finite value {a.tolist()} at t={t!r}, j={j}, x={x.tolist()}")
        out[what] = a
    return out


def _as_state(value, n, what, t, j, x):
    """A map's output as a float array of shape (n,), or a clear error naming the map."""
    try:
        out = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{what} must return an array of {n} numbers; at t={t!r}, j={j}, x={np.asarray(x).tolist()} "
                        f"it returned {type(value).__name__} {value!r:.80}") from None
    if out.shape != (n,):
        if value is None:                       # asarray(None) is a 0-d nan
            raise TypeError(f"{what} must return an array of {n} numbers; at t={t!r}, j={j}, "
                            f"x={np.asarray(x).tolist()} it returned None (a missing return?)")
        raise ValueError(f"{what} returned shape {out.shape} at t={t!r}, j={j}; expected ({n},)")
    return out
