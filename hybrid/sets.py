"""Flow and jump sets as sublevel sets of signed guard functions.

A set is built from *atoms* ``Sublevel(h) = {x : h(x) <= 0}`` combined with
``&`` (intersection), ``|`` (union) and ``~`` (complement), plus the constants
:data:`everywhere` and :data:`nowhere`.

Every set carries one continuous *guard* ``h_S`` with ``S = {h_S <= 0}``:

* an atom's guard is its ``h``;
* ``A & B`` has guard ``max(h_A, h_B)``;
* ``A | B`` has guard ``min(h_A, h_B)``;
* ``~A`` has guard ``-h_A``.

Because max and min of continuous functions are continuous, the composite guard
changes sign exactly where membership changes, so the solver can locate the
crossing by root finding to solver tolerance. A plain boolean indicator cannot
be located (a root finder only sees it jump somewhere inside a step), which is
why sets are not given as ``bool``-valued functions here.

The complement of a closed set ``{h <= 0}`` is ``{h > 0}``, which is open; the
Goebel-Sanfelice-Teel framework wants closed flow and jump sets, so ``~A``
returns the closure ``{h >= 0}``. Note that ``A`` and ``~A`` therefore share
their boundary.

Guard functions may take ``(x)``, ``(x, t)`` or ``(x, t, j)`` and must return
a real number. Membership tests accept a tolerance ``tol`` (default
:data:`DEFAULT_TOL`): ``x`` is in ``S`` when ``h_S(x) <= tol``. The tolerance
exists because a located crossing may sit ~1e-15 on the wrong side of its
boundary.
"""

from __future__ import annotations

import inspect
import math

__all__ = [
    "DEFAULT_TOL",
    "Set",
    "Sublevel",
    "Superlevel",
    "Intersection",
    "Union",
    "everywhere",
    "nowhere",
    "as_set",
    "normalize_callable",
]

#: Default absolute tolerance on guard values for membership tests.
DEFAULT_TOL = 1e-9


def _arity(func, what):
    """Number of positional arguments ``func`` wants: 1 (x), 2 (x, t) or 3 (x, t, j).

    Only arguments without defaults count.
    """
    if not callable(func):
        raise TypeError(f"{what} must be callable, got {type(func).__name__}")
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):  # builtins, some C callables
        return 1
    params = [p for p in sig.parameters.values()
              if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    var = any(p.kind == p.VAR_POSITIONAL for p in sig.parameters.values())
    required = [p for p in params if p.default is p.empty]
    if var:
        return 3
    if len(required) > 3:
        raise TypeError(f"{what} must take (x), (x, t) or (x, t, j); it requires {len(required)} arguments")
    if not params:
        raise TypeError(f"{what} must take (x), (x, t) or (x, t, j); it takes no arguments")
    # arguments with defaults are left alone (so `lambda x, a=a: ...` is a function of x)
    return max(1, len(required))


def normalize_callable(func, what):
    """Wrap ``func`` taking (x), (x, t) or (x, t, j) as a function of (x, t, j)."""
    n = _arity(func, what)
    if n == 3:
        return func
    if n == 2:
        return lambda x, t, j: func(x, t)
    return lambda x, t, j: func(x)


class Set:
    """A closed set ``{x : guard(x, t, j) <= 0}``; combine with ``&``, ``|``, ``~``."""

    #: True for :data:`everywhere`, False for :data:`nowhere`, None otherwise.
    constant = None

    def guard(self):
        """The composite guard as a function ``(x, t, j) -> float`` (``<= 0`` inside)."""
        raise NotImplementedError

    def atoms(self):
        """The :class:`Sublevel` atoms the set is built from, in order."""
        raise NotImplementedError

    def combine(self, values):
        """Composite guard from given atom values (one per :meth:`atoms`, in order)."""
        return self._combine(iter(values))

    def _combine(self, it):
        raise NotImplementedError

    def value(self, x, t=0.0, j=0):
        """Guard value at ``(x, t, j)``: ``<= 0`` inside, ``> 0`` outside."""
        return float(self.guard()(x, t, j))

    def contains(self, x, t=0.0, j=0, tol=DEFAULT_TOL):
        """True if ``guard(x, t, j) <= tol``."""
        return self.value(x, t, j) <= tol

    def __contains__(self, x):
        return self.contains(x)

    def __and__(self, other):
        return Intersection(self, as_set(other))

    def __rand__(self, other):
        return Intersection(as_set(other), self)

    def __or__(self, other):
        return Union(self, as_set(other))

    def __ror__(self, other):
        return Union(as_set(other), self)

    def __invert__(self):
        raise NotImplementedError


class _Everywhere(Set):
    constant = True

    def guard(self):
        return _minus_inf

    def atoms(self):
        return ()

    def _combine(self, it):
        return -math.inf

    def __invert__(self):
        return nowhere

    def __repr__(self):
        return "everywhere"


class _Nowhere(Set):
    constant = False

    def guard(self):
        return _plus_inf

    def atoms(self):
        return ()

    def _combine(self, it):
        return math.inf

    def __invert__(self):
        return everywhere

    def __repr__(self):
        return "nowhere"


def _minus_inf(x, t, j):
    return -math.inf


def _plus_inf(x, t, j):
    return math.inf


#: The whole state space (guard -inf).
everywhere = _Everywhere()
#: The empty set (guard +inf).
nowhere = _Nowhere()


class Sublevel(Set):
    """``{x : h(x) <= 0}`` for a continuous signed guard ``h``.

    Parameters
    ----------
    h : callable
        ``h(x)``, ``h(x, t)`` or ``h(x, t, j)`` returning a real number.
    name : str, optional
        A label used in reprs and diagnostics.
    """

    def __init__(self, h, name=None):
        self.h = h
        self._g = normalize_callable(h, "guard h")
        self._negated = False
        self.name = name or getattr(h, "__name__", "h")

    @classmethod
    def _from_normalized(cls, g, name, negated):
        obj = cls.__new__(cls)
        obj.h = g
        obj._g = g
        obj._negated = negated
        obj.name = name
        return obj

    def guard(self):
        return self._g

    def atoms(self):
        return (self,)

    def _combine(self, it):
        return next(it)

    def __invert__(self):
        g = self._g
        return Sublevel._from_normalized(lambda x, t, j: -g(x, t, j),
                                         f"~{self.name}", not self._negated)

    def __repr__(self):
        return f"Sublevel({self.name})"


def Superlevel(h, name=None):
    """``{x : h(x) >= 0}``, i.e. ``Sublevel(-h)``."""
    g = normalize_callable(h, "guard h")
    return Sublevel._from_normalized(lambda x, t, j: -g(x, t, j),
                                     name or f"-{getattr(h, '__name__', 'h')}", True)


class _Combination(Set):
    """Intersection or union: a reduction (max or min) of the parts' guards.

    ``_absorbing`` is the constant that makes the whole set constant (``False``,
    nowhere, for an intersection; ``True``, everywhere, for a union); the other
    constant is the identity and drops out.
    """

    _reduce = None      # max or min
    _symbol = "?"
    _absorbing = None   # the constant value (True/False) that absorbs the combination
    _complement = None  # the class of the De Morgan dual

    def __new__(cls, *parts):
        parts = [as_set(p) for p in parts]
        if any(p.constant is cls._absorbing for p in parts):
            return everywhere if cls._absorbing else nowhere
        parts = [p for p in parts if p.constant is None]
        if not parts:
            return nowhere if cls._absorbing else everywhere
        if len(parts) == 1:
            return parts[0]
        return super().__new__(cls)

    def __init__(self, *parts):
        flat = []
        for p in parts:
            p = as_set(p)
            if p.constant is not None:
                continue                      # the identity element (absorbing ones never get here)
            flat.extend(p.parts if isinstance(p, type(self)) else (p,))
        self.parts = tuple(flat)
        reduce = type(self)._reduce
        gs = tuple(p.guard() for p in self.parts)
        if len(gs) == 2:
            a, b = gs
            self._guard = lambda x, t, j: reduce(a(x, t, j), b(x, t, j))
        else:
            self._guard = lambda x, t, j: reduce([g(x, t, j) for g in gs])

    def atoms(self):
        out = []
        for p in self.parts:
            out.extend(p.atoms())
        return tuple(out)

    def guard(self):
        return self._guard

    def _combine(self, it):
        return type(self)._reduce([p._combine(it) for p in self.parts])

    def __invert__(self):
        return self._complement(*[~p for p in self.parts])

    def __repr__(self):
        return "(" + f" {self._symbol} ".join(repr(p) for p in self.parts) + ")"


class Intersection(_Combination):
    """``A & B & ...``; guard ``max(h_A, h_B, ...)``."""

    _symbol = "&"
    _reduce = max
    _absorbing = False


class Union(_Combination):
    """``A | B | ...``; guard ``min(h_A, h_B, ...)``."""

    _symbol = "|"
    _reduce = min
    _absorbing = True


Intersection._complement = Union
Union._complement = Intersection


def as_set(obj, what="set"):
    """Return ``obj`` if it is a :class:`Set`; ``True``/``False``/``None`` map to everywhere/nowhere.

    A callable is refused with an explanation: a boolean indicator cannot be
    located by an event solver; wrap a signed guard in :class:`Sublevel`.
    """
    if isinstance(obj, Set):
        return obj
    if obj is True:
        return everywhere
    if obj is False or obj is None:
        return nowhere
    if callable(obj):
        raise TypeError(
            f"{what} must be a hybrid.sets.Set, got a plain function. A boolean indicator cannot be "
            "located by an event solver; give a signed guard instead, e.g. Sublevel(lambda x: x[0]) "
            "for {x : x[0] <= 0}, and combine atoms with &, | and ~.")
    raise TypeError(f"{what} must be a hybrid.sets.Set (or True/False), got {type(obj).__name__}")
