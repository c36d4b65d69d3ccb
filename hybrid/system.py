"""The hybrid system data (C, f, D, g) of Goebel, Sanfelice and Teel.

    x' = f(x)    for x in C        (flow)
    x+ = g(x)    for x in D        (jump)

References
----------
R. Goebel, R. G. Sanfelice, A. R. Teel, *Hybrid Dynamical Systems: Modeling,
Stability, and Robustness*, Princeton University Press, 2012.
"""

from __future__ import annotations

import numpy as np

from .sets import as_set, everywhere, nowhere, normalize_callable

__all__ = ["HybridSystem"]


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
                 state_names=None, dimension=None, name=None):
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
        self.state_names = state_names
        self.dimension = dimension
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
