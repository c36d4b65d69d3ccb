"""Hybrid systems written with sympy and compiled to fast numeric callables.

Write the flow map f, the jump map g and the sets C and D as sympy
expressions; :func:`symbolic_system` turns them into a
:class:`hybrid.HybridSystem` whose maps and guards are plain Python functions
generated once by :func:`sympy.lambdify` (with common-subexpression
elimination), so the solver never touches sympy while it runs.

Sets
----
C and D are sympy relationals combined with ``And``, ``Or`` and ``Not`` (or
``&``, ``|``, ``~``), or ``True``/``False``. Each relational becomes a
:class:`hybrid.sets.Sublevel` atom ``{h <= 0}`` with the signed guard

===================  ==============  ====================================
relational           guard ``h``     note
===================  ==============  ====================================
``a <= b``           ``a - b``
``a >= b``           ``b - a``
``a < b``            ``a - b``       closure: same as ``a <= b``
``a > b``            ``b - a``       closure: same as ``a >= b``
``Eq(a, b)``         ``|a - b|``     touches zero, never crosses it
===================  ==============  ====================================

and the atoms are combined with the ``&``, ``|``, ``~`` of
:mod:`hybrid.sets` (guards ``max``, ``min``, ``-``). Strict inequalities are
replaced by their closures because flow and jump sets are closed in the
Goebel-Sanfelice-Teel framework.

``Eq(a, b)`` is the zero set of ``|a - b|``, a guard that is never negative:
a *flow* that passes through ``a = b`` does not change the sign of the guard,
so the solver cannot locate the instant (it only sees positive values on both
sides). An equality set is right for points reached by a jump, for a state
that starts on it, or for a flow set that the state sits in (e.g.
``D = Eq(x, 1) | Eq(x, 2)`` of HyEQ's Example 1.8, reached by jumps). To
make a flow stop on ``a = b``, write the side it comes from, e.g.
``a >= b``. ``Ne`` is refused: the closure of ``{a != b}`` is in general the
whole space; say ``True`` if that is what you mean.

Parameters
----------
Parameters are sympy symbols given numeric values at build time; they are
substituted before compilation, so they cost nothing per call. Rebuild the
system to change them.

References
----------
R. Goebel, R. G. Sanfelice, A. R. Teel, *Hybrid Dynamical Systems: Modeling,
Stability, and Robustness*, Princeton University Press, 2012 (closed sets C, D:
Assumption 6.5).
"""

from __future__ import annotations

import numbers

import numpy as np
import sympy as sp
from sympy.core.relational import Relational
from sympy.logic.boolalg import Boolean, BooleanFunction, BooleanFalse, BooleanTrue

from .sets import Set, Sublevel, everywhere, nowhere
from .system import HybridSystem

__all__ = [
    "symbolic_system",
    "symbolic_set",
    "compile_map",
    "compile_scalar",
    "relational_guard",
    "SymbolicHybridSystem",
]

_array = np.array


# ----------------------------------------------------------------------------------------
# argument checking
# ----------------------------------------------------------------------------------------

def _as_states(states):
    if isinstance(states, sp.Symbol):
        states = (states,)
    elif isinstance(states, sp.MatrixBase):
        states = tuple(states)
    try:
        states = tuple(states)
    except TypeError:
        raise TypeError(f"states must be a sequence of sympy Symbols, got {type(states).__name__}") from None
    if not states:
        raise ValueError("states must name at least one state")
    for s in states:
        if not isinstance(s, sp.Symbol):
            raise TypeError(f"states must be sympy Symbols, got {s!r} of type {type(s).__name__}")
    if len(set(states)) != len(states):
        raise ValueError(f"states must be distinct, got {states}")
    return states


def _as_symbol(s, what):
    if s is None:
        return None
    if not isinstance(s, sp.Symbol):
        raise TypeError(f"{what} must be a sympy Symbol or None, got {s!r}")
    return s


def _as_params(params):
    """Mapping Symbol-or-name -> value, as a dict Symbol -> Float."""
    if params is None:
        return {}
    if not hasattr(params, "items"):
        raise TypeError(f"params must be a mapping from sympy Symbols to numbers, got {type(params).__name__}")
    out = {}
    for key, value in params.items():
        sym = sp.Symbol(key) if isinstance(key, str) else key
        if not isinstance(sym, sp.Symbol):
            raise TypeError(f"params keys must be sympy Symbols (or their names), got {key!r}")
        if isinstance(value, sp.Basic):
            if value.free_symbols:
                raise ValueError(f"parameter {sym} must have a numeric value, got {value}")
            value = complex(value) if not value.is_real else float(value)
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise TypeError(f"parameter {sym} must have a real numeric value, got {value!r}")
        if not np.isfinite(float(value)):
            raise ValueError(f"parameter {sym} must be finite, got {value!r}")
        out[sym] = sp.Integer(value) if isinstance(value, numbers.Integral) else sp.Float(float(value))
    return out


class _Context:
    """States, parameters, time and jump-counter symbols shared by all compiled pieces."""

    def __init__(self, states, params=None, time=None, jump_counter=None, modules="math", cse=True):
        self.states = _as_states(states)
        self.params = _as_params(params)
        self.time = _as_symbol(time, "time")
        self.jump_counter = _as_symbol(jump_counter, "jump_counter")
        self.modules = modules
        self.cse = bool(cse)
        special = [s for s in (self.time, self.jump_counter) if s is not None]
        if self.time is not None and self.time == self.jump_counter:
            raise ValueError("time and jump_counter must be different symbols")
        for s in special:
            if s in self.states:
                raise ValueError(f"{s} is both a state and the time/jump-counter symbol")
        for p in self.params:
            if p in self.states or p in special:
                raise ValueError(f"{p} is both a parameter and a state/time/jump-counter symbol")
        # time and j get fresh dummies when not given, so the generated signature is always (x, t, j)
        self.t_sym = self.time if self.time is not None else sp.Dummy("t")
        self.j_sym = self.jump_counter if self.jump_counter is not None else sp.Dummy("j")
        self.allowed = set(self.states) | set(special)

    def prepare(self, expr, what):
        """Sympify, substitute parameters, and check that no unknown symbol is left."""
        try:
            expr = sp.sympify(expr)
        except (sp.SympifyError, TypeError) as exc:
            raise TypeError(f"{what} is not a sympy expression: {expr!r}") from exc
        if self.params:
            expr = expr.xreplace(self.params)
        unknown = {s for s in expr.free_symbols if s not in self.allowed}
        if unknown:
            names = ", ".join(sorted(str(s) for s in unknown))
            hint = []
            if self.time is None:
                hint.append("time=<Symbol> for t")
            if self.jump_counter is None:
                hint.append("jump_counter=<Symbol> for j")
            raise ValueError(f"{what} uses unknown symbol(s) {names}; declare them as states, give them "
                             f"values in params" + (", or pass " + " / ".join(hint) if hint else ""))
        return expr

    def lambdify(self, expr):
        args = [list(self.states), self.t_sym, self.j_sym]
        return sp.lambdify(args, expr, modules=self.modules, cse=self.cse, docstring_limit=0)


def _as_vector(exprs, n, what):
    if isinstance(exprs, sp.MatrixBase):
        exprs = list(exprs)
    elif isinstance(exprs, (sp.Basic, numbers.Number)) and not isinstance(exprs, sp.Tuple):
        exprs = [exprs]
    else:
        try:
            exprs = list(exprs)
        except TypeError:
            raise TypeError(f"{what} must be a sequence of sympy expressions, got {type(exprs).__name__}") from None
    if len(exprs) != n:
        raise ValueError(f"{what} has {len(exprs)} components but there are {n} states")
    return exprs


# ----------------------------------------------------------------------------------------
# compiling maps
# ----------------------------------------------------------------------------------------

def _wrap_vector(fn, n, source):
    def compiled(x, t, j):
        try:
            xs = x.tolist()
        except AttributeError:
            xs = list(x)
        return _array(fn(xs, t, j), dtype=float)

    compiled.__doc__ = f"Compiled map F(x, t, j) ({n} components, float array).\n\n{source}"
    return compiled


def _wrap_scalar(fn):
    def compiled(x, t, j):
        try:
            xs = x.tolist()
        except AttributeError:
            xs = list(x)
        return fn(xs, t, j)

    return compiled


def compile_map(exprs, states, params=None, time=None, jump_counter=None, *, modules="math", cse=True):
    """Compile a vector of sympy expressions to ``F(x, t, j) -> ndarray``.

    Parameters
    ----------
    exprs : sequence of sympy expressions (or a sympy Matrix)
        One entry per state.
    states : sequence of sympy.Symbol
        The state components, in the order of ``x``.
    params : mapping, optional
        ``{Symbol or name: number}``, substituted before compilation.
    time, jump_counter : sympy.Symbol, optional
        Symbols that stand for ``t`` and ``j`` in the expressions.
    modules : str or list
        Passed to :func:`sympy.lambdify`. The default ``"math"`` generates
        plain-Python scalar code, the fastest for one state at a time.
    cse : bool
        Common-subexpression elimination in the generated code.

    Returns
    -------
    callable
        ``F(x, t, j)`` returning a float array of shape ``(len(exprs),)``. All
        three arguments are required (pass ``0.0, 0`` if the map depends on
        neither), so :class:`hybrid.HybridSystem` always hands them over.

    Examples
    --------
    >>> import sympy as sp
    >>> h, v, g = sp.symbols("h v g")
    >>> F = compile_map([v, -g], [h, v], params={g: 9.81})
    >>> F([1.0, 2.0], 0.0, 0)
    array([ 2.  , -9.81])
    """
    ctx = _Context(states, params, time, jump_counter, modules, cse)
    return _compile_vector(ctx, exprs, "map")[0]


def _compile_vector(ctx, exprs, what):
    n = len(ctx.states)
    exprs = [ctx.prepare(e, f"{what}[{k}]") for k, e in enumerate(_as_vector(exprs, n, what))]
    for k, e in enumerate(exprs):
        if isinstance(e, Boolean) and not isinstance(e, sp.Expr):
            raise TypeError(f"{what}[{k}] must be an expression, got the condition {e}")
    fn = ctx.lambdify(tuple(exprs))
    return _wrap_vector(fn, n, f"{what}: {tuple(exprs)}"), tuple(exprs)


def compile_scalar(expr, states, params=None, time=None, jump_counter=None, *, modules="math", cse=True):
    """Compile one sympy expression to ``h(x, t, j) -> float`` (all three arguments required).

    Same parameters as :func:`compile_map`.

    >>> import sympy as sp
    >>> x, y = sp.symbols("x y")
    >>> h = compile_scalar(x**2 + y**2 - 1, [x, y])
    >>> h([1.0, 1.0], 0.0, 0)
    1.0
    """
    ctx = _Context(states, params, time, jump_counter, modules, cse)
    expr = ctx.prepare(expr, "expression")
    return _wrap_scalar(ctx.lambdify(expr))


# ----------------------------------------------------------------------------------------
# sets
# ----------------------------------------------------------------------------------------

def relational_guard(rel):
    """The signed guard ``h`` of a sympy relational, with ``{rel} = closure{h <= 0}``.

    ``a <= b`` and ``a < b`` give ``a - b``; ``a >= b`` and ``a > b`` give
    ``b - a``; ``Eq(a, b)`` gives ``Abs(a - b)`` (zero on the set, positive
    off it: a flow cannot be stopped by it, see the module notes).

    >>> import sympy as sp
    >>> h, v = sp.symbols("h v")
    >>> relational_guard(h >= 0), relational_guard(v < 2), relational_guard(sp.Eq(h, 1))
    (-h, v - 2, Abs(h - 1))
    """
    if not isinstance(rel, Relational):
        raise TypeError(f"expected a sympy relational (<=, >=, <, >, Eq), got {rel!r}")
    a, b = rel.lhs, rel.rhs
    if isinstance(rel, (sp.LessThan, sp.StrictLessThan)):
        return a - b
    if isinstance(rel, (sp.GreaterThan, sp.StrictGreaterThan)):
        return b - a
    if isinstance(rel, sp.Equality):
        return sp.Abs(a - b)
    if isinstance(rel, sp.Unequality):
        raise ValueError(f"{rel}: the closure of an inequation a != b is in general the whole space, "
                         "which no signed guard describes; use True (everywhere) or a strict inequality")
    raise TypeError(f"unsupported relational {rel!r}")


def _build_set(expr, ctx, what):
    if isinstance(expr, Set):
        return expr
    if expr is None:
        return nowhere
    if isinstance(expr, (bool, np.bool_)):
        return everywhere if expr else nowhere
    if isinstance(expr, sp.Basic):
        expr = ctx.prepare(expr, what)
    if isinstance(expr, BooleanTrue):
        return everywhere
    if isinstance(expr, BooleanFalse):
        return nowhere
    if isinstance(expr, Relational):
        guard = relational_guard(expr)
        return Sublevel(_wrap_scalar(ctx.lambdify(guard)), name=str(expr))
    if isinstance(expr, sp.And):
        out = everywhere
        for arg in expr.args:
            out = out & _build_set(arg, ctx, what)
        return out
    if isinstance(expr, sp.Or):
        out = nowhere
        for arg in expr.args:
            out = out | _build_set(arg, ctx, what)
        return out
    if isinstance(expr, sp.Not):
        return ~_build_set(expr.args[0], ctx, what)
    if isinstance(expr, BooleanFunction) and isinstance(expr, Boolean):
        # Implies, Xor, Equivalent, ITE, Nand, Nor: rewrite with And/Or/Not
        nnf = sp.logic.boolalg.to_nnf(expr, simplify=False)
        if nnf == expr:
            raise TypeError(f"{what}: cannot convert {expr} to And/Or/Not of relationals")
        return _build_set(nnf, ctx, what)
    hint = ""
    if isinstance(expr, sp.Expr):
        hint = f" (an expression, not a condition; did you mean {expr} <= 0?)"
    raise TypeError(f"{what} must be a sympy relational such as h >= 0, combined with And/Or/Not, "
                    f"or True/False; got {expr!r}{hint}")


def symbolic_set(expr, states, params=None, time=None, jump_counter=None, *, modules="math", cse=True):
    """Compile a sympy condition to a :class:`hybrid.sets.Set`.

    Parameters
    ----------
    expr : sympy relational, And/Or/Not of relationals, True/False, or a hybrid.sets.Set
        E.g. ``(h <= 0) & (v <= 0)``. Strict inequalities are taken as their
        closures; ``Eq(a, b)`` becomes ``{|a - b| <= 0}``.
    states, params, time, jump_counter, modules, cse
        As in :func:`compile_map`.

    Returns
    -------
    hybrid.sets.Set
        Built from one :class:`~hybrid.sets.Sublevel` atom per relational.

    Examples
    --------
    >>> import sympy as sp
    >>> h, v = sp.symbols("h v")
    >>> D = symbolic_set((h <= 0) & (v <= 0), [h, v])
    >>> D.contains([0.0, -1.0]), D.contains([0.0, 1.0]), D.value([-0.5, -2.0])
    (True, False, -0.5)
    """
    ctx = _Context(states, params, time, jump_counter, modules, cse)
    return _build_set(expr, ctx, "set")


# ----------------------------------------------------------------------------------------
# systems
# ----------------------------------------------------------------------------------------

class SymbolicHybridSystem(HybridSystem):
    """A :class:`hybrid.HybridSystem` compiled from sympy; keeps its expressions.

    Built by :func:`symbolic_system`. Besides everything a HybridSystem has:

    Attributes
    ----------
    states : tuple of sympy.Symbol
    flow_exprs, jump_exprs : tuple of sympy.Expr
        f and g after parameter substitution.
    flow_set_expr, jump_set_expr
        C and D as given (before parameter substitution).
    params : dict
        ``{Symbol: value}`` substituted at build time.
    time, jump_counter : sympy.Symbol or None
    """

    def __init__(self, ctx, flow, flow_exprs, jump, jump_exprs, flow_set, jump_set,
                 flow_set_expr, jump_set_expr, state_names, name):
        super().__init__(flow, jump, flow_set, jump_set, state_names=state_names, name=name)
        self._ctx = ctx
        self.states = ctx.states
        self.flow_exprs = flow_exprs
        self.jump_exprs = jump_exprs
        self.flow_set_expr = flow_set_expr
        self.jump_set_expr = jump_set_expr
        self.params = {k: float(v) for k, v in ctx.params.items()}
        self.time = ctx.time
        self.jump_counter = ctx.jump_counter
        self._jac = None

    def flow_jacobian_exprs(self):
        """``df/dx`` as a sympy Matrix (n, n)."""
        return sp.Matrix(self.flow_exprs).jacobian(sp.Matrix(self.states))

    def flow_jacobian(self, x, t=0.0, j=0):
        """``df/dx`` at ``(x, t, j)``, a float array of shape (n, n) (compiled on first use)."""
        if self._jac is None:
            n = len(self.states)
            J = self.flow_jacobian_exprs()
            fn = self._ctx.lambdify(tuple(tuple(J.row(r)) for r in range(n)))

            def jac(x, t=0.0, j=0):
                try:
                    xs = x.tolist()
                except AttributeError:
                    xs = list(x)
                return _array(fn(xs, t, j), dtype=float)

            self._jac = jac
        return self._jac(x, t, j)

    def scipy_jacobian(self):
        """``jac(t, y)`` for implicit solvers: ``solve(H, ..., method="Radau",
        solver_options={"jac": H.scipy_jacobian()})``.

        Raises ValueError if f depends on the jump counter (scipy's ``jac`` does
        not know j).
        """
        if self.jump_counter is not None and any(e.has(self.jump_counter) for e in self.flow_exprs):
            raise ValueError("the flow map depends on the jump counter; scipy's jac(t, y) cannot know j")
        self.flow_jacobian(np.zeros(len(self.states)))  # compile
        jac = self._jac
        return lambda t, y: jac(y, t, 0)


def symbolic_system(states, flow, jump, flow_set=True, jump_set=False, params=None, time=None,
                    state_names=None, *, jump_counter=None, name=None, modules="math", cse=True):
    """Build a :class:`hybrid.HybridSystem` from sympy expressions.

    Parameters
    ----------
    states : sequence of sympy.Symbol
        The state components ``x = (x_0, ..., x_{n-1})``.
    flow : sequence of sympy expressions (or a sympy Matrix)
        f, one entry per state: ``dx_k/dt = flow[k]``.
    jump : sequence of sympy expressions
        g, one entry per state: ``x_k+ = jump[k]``.
    flow_set, jump_set : sympy condition, True/False, or hybrid.sets.Set
        C and D: relationals combined with And/Or/Not (``&``, ``|``, ``~``),
        converted as described in the module notes. Default C = everywhere,
        D = nowhere.
    params : mapping, optional
        ``{Symbol or name: number}``; substituted at build time.
    time : sympy.Symbol, optional
        The symbol for ``t``, if f, g, C or D depend on time.
    state_names : sequence of str, optional
        Default: the names of the state symbols.
    jump_counter : sympy.Symbol, optional
        The symbol for ``j``, if anything depends on the jump counter.
    name : str, optional
    modules : str or list
        :func:`sympy.lambdify` modules; ``"math"`` (default) is fastest for
        scalar code. Use ``["math", "numpy"]`` only if a function is missing.
    cse : bool
        Common-subexpression elimination in the generated code.

    Returns
    -------
    SymbolicHybridSystem
        A HybridSystem whose f, g and guards are compiled Python functions
        ``(x, t, j)``; f and g return float arrays (evaluate them with
        ``system.flow(x)``, ``system.jump(x)``).

    Raises
    ------
    TypeError
        A set is not a condition (e.g. a bare expression), a state is not a
        Symbol, a parameter is not a number.
    ValueError
        ``flow``/``jump`` have the wrong number of components, an expression
        uses a symbol that is neither a state, a parameter, ``time`` nor
        ``jump_counter``, or a set uses ``Ne``.

    Examples
    --------
    The bouncing ball, height ``h`` and velocity ``v``:

    >>> import sympy as sp
    >>> import hybrid
    >>> h, v, g, lam = sp.symbols("h v g lambda")
    >>> ball = symbolic_system([h, v], flow=[v, -g], jump=[0, -lam * v],
    ...                        flow_set=h >= 0, jump_set=(h <= 0) & (v <= 0),
    ...                        params={g: 9.81, lam: 0.8}, state_names=["height", "velocity"])
    >>> ball.flow([1.0, 2.0])
    array([ 2.  , -9.81])
    >>> sol = hybrid.solve(ball, [1.0, 0.0], (0.0, 2.0), j_max=3)
    >>> round(float(sol.jump_times[0]), 6)   # sqrt(2 h0 / g)
    0.451524
    """
    ctx = _Context(states, params, time, jump_counter, modules, cse)
    f, f_exprs = _compile_vector(ctx, flow, "flow")
    g, g_exprs = _compile_vector(ctx, jump, "jump")
    C = _build_set(flow_set, ctx, "flow_set")
    D = _build_set(jump_set, ctx, "jump_set")
    if state_names is None:
        state_names = [str(s) for s in ctx.states]
    elif len(state_names) != len(ctx.states):
        raise ValueError(f"{len(state_names)} state_names for {len(ctx.states)} states")
    return SymbolicHybridSystem(ctx, f, f_exprs, g, g_exprs, C, D, flow_set, jump_set,
                                state_names, name or "SymbolicHybridSystem")
