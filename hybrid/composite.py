"""Subsystems with inputs and outputs, connected by name into one :class:`~hybrid.HybridSystem`.

A :class:`HybridSubsystem` is a hybrid system with an input ``u`` and an output ``y``::

    x' = f(x, u)   for (x, u) in C        x+ = g(x, u)   for (x, u) in D        y = h(x)

(``y = h(x, u)`` for a *feedthrough* block, e.g. a static gain). :func:`connect`
wires subsystems output-to-input by name and returns a :class:`CompositeSystem`,
an ordinary :class:`hybrid.HybridSystem` that :func:`hybrid.solve` integrates.

Semantics
---------
State layout
    ``x = (x_1, ..., x_N, k_1, ..., k_N)``: the subsystems' states in the order
    the subsystems were given, then one jump counter ``k_i`` per subsystem (a
    float holding an integer, ``k_i' = 0``). :meth:`CompositeSystem.slice` and
    :meth:`CompositeSystem.counter_index` give the positions; state names are
    ``"<sub>.<state>"`` and ``"<sub>.j"``. A subsystem's ``j`` argument is its
    own counter ``k_i``, not the composite's ``j``.
Inputs
    During flows each input is computed from the other subsystems' outputs at
    the same instant. At a jump all inputs are computed once from the pre-jump
    state, and every jump map sees those.
Flow set
    ``C = {x : (x_i, u_i) in C_i for every i}`` (guard ``max_i h_Ci``): the
    whole flows only while every subsystem can. Subsystems with
    ``C_i = everywhere`` contribute nothing and are left out of the guard.
Jump set and jump map
    ``D = {x : (x_i, u_i) in D_i for some i}`` (guard ``min_i h_Di``;
    subsystems with ``D_i = nowhere`` are left out). The jump map applies
    ``g_i`` to every subsystem that is in its own ``D_i`` (guard ``<= jump_tol``,
    default :data:`hybrid.sets.DEFAULT_TOL`) and raises its ``k_i`` by one; the
    others hold their state. Subsystems that reach their ``D_i`` at the same
    instant therefore jump in *one* composite jump. (Should no subsystem pass
    the tolerance test, e.g. because ``solve`` ran with a larger ``set_tol``,
    the ones with the smallest guard value jump, so a composite jump always
    moves something.) A jump that a jump causes (an output changes and puts
    another subsystem in its D) is a second composite jump at the same ``t``.
Algebraic loops
    Outputs are evaluated once per call in an order fixed at construction:
    state outputs ``h(x)`` first, then feedthrough outputs ``h(x, u)`` in
    topological order. A cycle of feedthrough blocks has no such order and is
    refused with :class:`AlgebraicLoopError` naming the loop.
Speed
    Everything is resolved when the composite is built: the flow map and the
    C and D guards are generated as flat Python functions with the slices as
    constants (see :attr:`CompositeSystem.source`), so nothing is looked up by
    name while the solver runs and guards that do not take ``u`` do not
    compute any outputs.

Function signatures
-------------------
``f`` and ``g`` take ``(x, u)``, ``(x, u, t)`` or ``(x, u, t, j)`` (``(x)`` is
accepted too). Set guards take ``(x)``, ``(x, u)`` or ``(x, u, t)``: write
``Sublevel(lambda x, u: ...)``. (The guards of :mod:`hybrid.sets` are
evaluated positionally as ``(x, t, j)``; the composite passes ``(x_i, u_i, t)``
in those positions.) ``Sublevel`` atoms whose function takes only ``x`` are
recognised and evaluated without computing ``u``; ``Superlevel`` and ``~``
hide their function, so they are always given ``u``.
"""

from __future__ import annotations

import inspect
import math
import re
from collections.abc import Mapping

import numpy as np

from .sets import DEFAULT_TOL, Set, Sublevel, as_set, everywhere, nowhere
from .system import HybridSystem

__all__ = [
    "HybridSubsystem", "CompositeSystem", "connect", "WiringError", "AlgebraicLoopError",
    "zero_order_hold", "linear_system", "memoryless",
]

_EMPTY = np.zeros(0)
_EMPTY.setflags(write=False)
_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_ENDPOINT_RE = re.compile(r"^\s*(?P<sub>[^.\[\]\s]+)\.(?P<sig>[^.\[\]\s]+)\s*(?:\[(?P<idx>[^\]]*)\])?\s*$")



def _add_note(exc, text):
    """Keep the user's exception and add a note naming the block (PEP 678; Python < 3.11 keeps the
    note in ``__notes__`` without printing it)."""
    if hasattr(exc, "add_note"):
        exc.add_note(text)
    else:                                                  # pragma: no cover - Python 3.10
        exc.__notes__ = [*getattr(exc, "__notes__", []), text]

class WiringError(ValueError):
    """A subsystem, port or connection is wrong: unknown name, wrong width, unconnected input."""


class AlgebraicLoopError(WiringError):
    """Feedthrough outputs form a cycle, so the outputs have no evaluation order."""


def _arity(func, what, allowed):
    """Number of positional arguments to pass to ``func`` (the largest in ``allowed`` it accepts)."""
    if not callable(func):
        raise TypeError(f"{what} must be callable, got {type(func).__name__}")
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):   # some builtins
        return min(allowed)
    params = [p for p in sig.parameters.values() if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    if any(p.kind == p.VAR_POSITIONAL for p in sig.parameters.values()):
        return max(allowed)
    required = sum(p.default is p.empty for p in params)
    fits = [n for n in allowed if required <= n <= len(params)]
    if not fits:
        raise TypeError(f"{what} must take {' or '.join(_SIGNATURES[n] for n in allowed)}; "
                        f"it takes {len(params)} positional arguments ({required} required)")
    return max(fits)


_SIGNATURES = {1: "(x)", 2: "(x, u)", 3: "(x, u, t)", 4: "(x, u, t, j)"}


def _dim(value, what, *, allow_zero=True):
    if isinstance(value, bool) or int(value) != value or value < (0 if allow_zero else 1):
        raise ValueError(f"{what} must be a {'non-negative' if allow_zero else 'positive'} integer, got {value!r}")
    return int(value)


def _names(names, dim, default, what):
    if names is None:
        return tuple(f"{default}{k}" for k in range(dim)) if dim != 1 else (default,)
    if isinstance(names, str):
        names = (names,)
    names = tuple(str(n) for n in names)
    if len(names) != dim:
        raise ValueError(f"{what} has {len(names)} names but dimension {dim}: {names}")
    if len(set(names)) != len(names):
        raise ValueError(f"{what} must be unique, got {names}")
    return names


class HybridSubsystem:
    """A hybrid system with input ``u`` and output ``y``, to be connected with :func:`connect`.

    Parameters
    ----------
    flow_map : callable or None
        ``f(x, u)``, ``f(x, u, t)`` or ``f(x, u, t, j)`` returning ``dx/dt``,
        shape ``(state_dim,)``. None: ``x' = 0``.
    jump_map : callable or None
        ``g(x, u)`` (or with ``t``, ``j``) returning ``x+``. None: ``x+ = x``.
    flow_set, jump_set : hybrid.sets.Set
        C and D over ``(x, u)``: guards take ``(x)``, ``(x, u)`` or
        ``(x, u, t)``. Defaults: everywhere and nowhere.
    output : callable or None
        ``y = h(x)``; with ``feedthrough=True``, ``y = h(x, u)``. Must return
        an array of shape ``(output_dim,)``. None: ``y = x``.
    state_dim, input_dim, output_dim : int
        ``output_dim`` defaults to ``state_dim`` when ``output`` is None.
    state_names, input_names, output_names : sequence of str, optional
        Component names; input and output names can be used in connections
        (``"plant.velocity"``). Defaults ``x0, x1, ...`` (``x`` if one),
        likewise ``u`` and ``y``.
    name : str
        Identifier used in connections (letters, digits, underscore).
    feedthrough : bool
        The output depends on the input (memoryless blocks, ``D != 0``).
    lists : bool
        The functions accept lists of floats and the output returns a list (faster in a
        ``signals="list"`` composite); in an array composite the output is converted to an array.
    jump_label : callable, optional
        ``jump_label(x, u) -> str``: which part of this subsystem jumps from ``(x, u)`` (parts
        joined by " & "), for a subsystem that wraps blocks of its own; the composite's
        :meth:`CompositeSystem.jump_label` (and so ``HybridSolution.jump_labels``) then reads
        ``"name.part"`` instead of ``"name"``.

    Attributes
    ----------
    j : the subsystem's jump counter is kept by the composite (see
        :meth:`CompositeSystem.counter_index`); ``f`` and ``g`` with a ``j``
        argument receive it.
    """

    def __init__(self, flow_map=None, jump_map=None, flow_set=everywhere, jump_set=nowhere, output=None, *,
                 state_dim, input_dim=0, output_dim=None, state_names=None, input_names=None,
                 output_names=None, name, feedthrough=False, lists=False, jump_label=None):
        if not isinstance(name, str) or not _NAME_RE.match(name):
            raise ValueError(f"subsystem name must be an identifier (letters, digits, _), got {name!r}")
        self.name = name
        self.state_dim = _dim(state_dim, f"{name}: state_dim")
        self.input_dim = _dim(input_dim, f"{name}: input_dim")
        if output_dim is None:
            if output is not None:
                raise ValueError(f"{name}: output_dim is required when an output function is given")
            output_dim = self.state_dim
        self.output_dim = _dim(output_dim, f"{name}: output_dim")
        if output is None and self.output_dim != self.state_dim:
            raise ValueError(f"{name}: output=None means y = x, but output_dim={self.output_dim} "
                             f"!= state_dim={self.state_dim}")
        self.feedthrough = bool(feedthrough)
        if self.feedthrough and output is None:
            raise ValueError(f"{name}: feedthrough=True needs an output function y(x, u)")
        self.state_names = _names(state_names, self.state_dim, "x", f"{name}: state_names")
        self.input_names = _names(input_names, self.input_dim, "u", f"{name}: input_names")
        self.output_names = _names(output_names, self.output_dim, "y", f"{name}: output_names")
        if self.input_dim > 1 and "u" in self.input_names:
            raise ValueError(f"{name}: 'u' names the whole input port; rename the input component")
        if self.output_dim > 1 and "y" in self.output_names:
            raise ValueError(f"{name}: 'y' names the whole output port; rename the output component")

        self.flow_map = flow_map
        self.jump_map = jump_map
        self.output = output
        if jump_label is not None and not callable(jump_label):
            raise TypeError(f"{name}: jump_label must be callable (x, u) -> str, got {jump_label!r}")
        self.jump_label = jump_label
        # written on sequences of floats (lists in a signals="list" composite's hot path, arrays
        # elsewhere), with an output returning a list; other blocks get arrays, converted for them
        self.lists = bool(lists)
        self.flow_arity = None if flow_map is None else _arity(flow_map, f"{name}: flow_map", (1, 2, 3, 4))
        self.jump_arity = None if jump_map is None else _arity(jump_map, f"{name}: jump_map", (1, 2, 3, 4))
        if output is None:
            self.output_arity = None
        elif self.feedthrough:
            self.output_arity = _arity(output, f"{name}: output (feedthrough)", (2,))
        else:
            self.output_arity = _arity(output, f"{name}: output", (1,))
        self.flow_set = as_set(flow_set, f"{name}: flow_set")
        self.jump_set = as_set(jump_set, f"{name}: jump_set")
        if self.state_dim == 0 and self.jump_set.constant is not False:
            raise ValueError(f"{name}: a subsystem without state cannot jump (jump_set must be nowhere)")

    # -- evaluation (for users and checks; the composite calls the functions directly) ---
    def flow(self, x, u, t=0.0, j=0):
        """``f(x, u, t, j)`` as a float array."""
        if self.flow_map is None:
            return np.zeros(self.state_dim)
        args = (x, u, t, j)[:self.flow_arity] if self.flow_arity > 1 else (x,)
        return np.asarray(self.flow_map(*args), dtype=float)

    def jump(self, x, u, t=0.0, j=0):
        """``g(x, u, t, j)`` as a float array."""
        if self.jump_map is None:
            return np.array(x, dtype=float)
        args = (x, u, t, j)[:self.jump_arity] if self.jump_arity > 1 else (x,)
        return np.asarray(self.jump_map(*args), dtype=float)

    def y(self, x, u=None):
        """The output at ``x`` (and ``u`` for a feedthrough block)."""
        if self.output is None:
            return np.array(x, dtype=float)
        return np.asarray(self.output(x, u) if self.feedthrough else self.output(x), dtype=float)

    def __repr__(self):
        ft = ", feedthrough" if self.feedthrough else ""
        return (f"<HybridSubsystem {self.name}: {self.state_dim} states, {self.input_dim} inputs, "
                f"{self.output_dim} outputs{ft}>")


# -------------------------------------------------------------------------------------------
# ready-made subsystems

def zero_order_hold(period, dim=1, *, name="zoh"):
    """Sampler and zero-order hold: samples its input every ``period`` and holds it.

    State ``(z_1, ..., z_dim, tau)``: the held values and a timer. Flows
    ``z' = 0, tau' = 1`` in ``C = {tau <= T}``; jumps ``z+ = u, tau+ = tau - T``
    in ``D = {tau >= T}``. Output ``y = z``. Start with ``tau = T`` to sample at
    ``t0``: jumps then happen at ``t0 + k T``. The reset ``tau - T`` (rather than
    0) carries the located event's rounding error over to the next period
    instead of accumulating it, so the k-th jump lies within a few ulps of
    ``t0 + k T``.

    Parameters
    ----------
    period : float
        Sampling period T > 0 (s).
    dim : int
        Number of sampled signals.
    name : str
    """
    T = float(period)
    if not (T > 0 and math.isfinite(T)):
        raise ValueError(f"{name}: period must be a positive finite number, got {period!r}")
    dim = _dim(dim, f"{name}: dim", allow_zero=False)
    n = dim + 1
    rate = np.zeros(n)
    rate[-1] = 1.0
    rate.setflags(write=False)

    def flow(x):                      # no input: the flow map computes no outputs for it
        return rate

    def jump(x, u):
        out = np.empty(n)
        out[:dim] = u
        out[dim] = x[dim] - T
        return out

    def output(x):
        return x[:dim]

    def timer_before_period(x):       # C: tau - T <= 0
        return x[dim] - T

    def timer_past_period(x):         # D: T - tau <= 0
        return T - x[dim]

    names = ("z",) if dim == 1 else tuple(f"z{k}" for k in range(dim))
    sub = HybridSubsystem(flow, jump, Sublevel(timer_before_period), Sublevel(timer_past_period), output,
                          state_dim=n, input_dim=dim, output_dim=dim, state_names=names + ("tau",),
                          name=name)
    sub.period = T
    return sub


def linear_system(A, B, C, D=None, *, name="linear", state_names=None, input_names=None, output_names=None):
    """Continuous LTI block ``x' = A x + B u, y = C x + D u`` (flows only).

    A nonzero ``D`` makes the block feedthrough.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    if A.shape != (n, n):
        raise ValueError(f"{name}: A must be square, got shape {A.shape}")
    B = np.asarray(B, dtype=float).reshape(n, -1) if np.size(B) else np.zeros((n, 0))
    m = B.shape[1]
    C = np.atleast_2d(np.asarray(C, dtype=float))
    if C.shape[1] != n:
        raise ValueError(f"{name}: C must have {n} columns (one per state), got shape {C.shape}")
    p = C.shape[0]
    if D is not None:
        D = np.atleast_2d(np.asarray(D, dtype=float))
        if D.shape != (p, m):
            raise ValueError(f"{name}: D must have shape {(p, m)}, got {D.shape}")
        if not np.any(D):
            D = None
    if m:
        def flow(x, u):
            return A @ x + B @ u
    else:
        def flow(x, u):
            return A @ x
    if D is None:
        def output(x):
            return C @ x
    else:
        def output(x, u):
            return C @ x + D @ u
    sub = HybridSubsystem(flow, None, everywhere, nowhere, output, state_dim=n, input_dim=m, output_dim=p,
                          state_names=state_names, input_names=input_names, output_names=output_names,
                          name=name, feedthrough=D is not None)
    sub.A, sub.B, sub.C, sub.D = A, B, C, (np.zeros((p, m)) if D is None else D)
    return sub


def memoryless(func, input_dim, output_dim, *, name="memoryless", input_names=None, output_names=None):
    """Feedthrough function block without state: ``y = func(u)``.

    ``func`` must return an array of shape ``(output_dim,)``.
    """
    if not callable(func):
        raise TypeError(f"{name}: func must be callable, got {type(func).__name__}")

    def output(x, u):
        return func(u)

    sub = HybridSubsystem(None, None, everywhere, nowhere, output, state_dim=0, input_dim=input_dim,
                          output_dim=output_dim, input_names=input_names, output_names=output_names,
                          name=name, feedthrough=True)
    sub._output_of_u = func           # the generated maps call func(u) directly
    return sub


# -------------------------------------------------------------------------------------------
# wiring

class _Endpoint:
    """A resolved port reference: subsystem index, component indices, and its label."""

    __slots__ = ("sub", "idx", "label")

    def __init__(self, sub, idx, label):
        self.sub, self.idx, self.label = sub, idx, label


def _parse_index(text, dim, label):
    text = text.strip()
    try:
        if ":" in text:
            parts = [int(p) if p.strip() else None for p in text.split(":")]
            if len(parts) > 3:
                raise ValueError
            idx = np.arange(dim)[slice(*parts)]
        else:
            k = int(text)
            if not -dim <= k < dim:
                raise WiringError(f"{label}: index {k} is out of range for a port of {dim} values")
            idx = np.array([k % dim])
    except WiringError:
        raise
    except ValueError:
        raise WiringError(f"{label}: cannot read index [{text}]; use [k], [a:b] or [a:b:c]") from None
    if idx.size == 0:
        raise WiringError(f"{label} selects no values (the port has {dim})")
    return idx


def _resolve(spec, role, subs, by_name):
    """Resolve ``"sub.y"``, ``"sub.y[0:2]"``, ``"sub.<name>"`` as a source (output) or destination (input)."""
    if not isinstance(spec, str):
        raise WiringError(f"a connection endpoint must be a string like 'plant.y' or 'plant.u[0]', got {spec!r}")
    m = _ENDPOINT_RE.match(spec)
    if not m:
        raise WiringError(f"cannot read connection endpoint {spec!r}; write 'subsystem.y', 'subsystem.u[k]', "
                          "'subsystem.y[a:b]' or 'subsystem.<component name>'")
    sname, sig, idx_text = m["sub"], m["sig"], m["idx"]
    if sname not in by_name:
        raise WiringError(f"{spec!r}: no subsystem named {sname!r}; subsystems are {', '.join(by_name)}")
    k = by_name[sname]
    sub = subs[k]
    port, dim, names = ("y", sub.output_dim, sub.output_names) if role == "source" else \
        ("u", sub.input_dim, sub.input_names)
    other_port, other_names = ("u", sub.input_names) if role == "source" else ("y", sub.output_names)
    if sig == port:
        if dim == 0:
            raise WiringError(f"{spec!r}: {sname} has no {'outputs' if port == 'y' else 'inputs'}")
        idx = np.arange(dim) if idx_text is None else _parse_index(idx_text, dim, f"{sname}.{port}")
        label = f"{sname}.{port}" if idx_text is None else f"{sname}.{port}[{idx_text.strip()}]"
        return _Endpoint(k, idx, label)
    if sig in names:
        if idx_text is not None:
            raise WiringError(f"{spec!r}: {sig!r} is one component; it takes no index")
        return _Endpoint(k, np.array([names.index(sig)]), f"{sname}.{sig}")
    if sig == other_port or sig in other_names:
        what = "an input" if role == "source" else "an output"
        need = "an output" if role == "source" else "an input"
        raise WiringError(f"{spec!r} is {what} of {sname}, but a connection's {role} must be {need} "
                          "(a dict maps destination: source; a list holds (source, destination) pairs)")
    raise WiringError(f"{spec!r}: {sname} has no {'output' if role == 'source' else 'input'} {sig!r}; "
                      f"its {'outputs' if role == 'source' else 'inputs'} are {port}"
                      + (f" ({', '.join(names)})" if dim else " (none)"))


def _pieces(src_sub, src_idx):
    """Group a destination port's sources into runs ``(sub, start, stop)`` of consecutive components."""
    runs = []
    for s, c in zip(src_sub, src_idx):
        if runs and runs[-1][0] == s and runs[-1][2] == c:
            runs[-1][2] = c + 1
        else:
            runs.append([int(s), int(c), int(c) + 1])
    return [tuple(r) for r in runs]


def _as_list(v):
    """An array block's output as a list, for a signals="list" composite."""
    return v.tolist() if isinstance(v, np.ndarray) else list(v)


class CompositeSystem(HybridSystem):
    """Subsystems connected output-to-input, as one :class:`hybrid.HybridSystem`.

    Build with :func:`connect` (same arguments). See the module docstring for
    the semantics and the state layout ``(x_1, ..., x_N, k_1, ..., k_N)``.

    Attributes
    ----------
    subsystems : tuple of HybridSubsystem
    connections : tuple of (str, str)
        The resolved ``(source, destination)`` pairs.
    output_order : tuple of str
        Subsystems whose outputs are evaluated, in evaluation order.
    source : str
        The generated flow map and guards (for inspection and debugging).
    jump_tol : float
    """

    def __init__(self, subsystems, connections=(), *, name="composite", jump_tol=DEFAULT_TOL, signals="array"):
        if isinstance(subsystems, Mapping):
            for key, s in subsystems.items():
                if getattr(s, "name", key) != key:
                    raise WiringError(f"subsystems[{key!r}] is named {s.name!r}; the keys must be the names")
            subs = tuple(subsystems.values())
        else:
            subs = tuple(subsystems)
        if not subs:
            raise WiringError("a composite needs at least one subsystem")
        for s in subs:
            if not isinstance(s, HybridSubsystem):
                raise TypeError(f"subsystems must be HybridSubsystem objects, got {type(s).__name__}")
        by_name = {}
        for k, s in enumerate(subs):
            if s.name in by_name:
                raise WiringError(f"two subsystems are named {s.name!r}; names must be unique")
            by_name[s.name] = k
        if not (jump_tol >= 0):
            raise ValueError(f"jump_tol must be >= 0, got {jump_tol!r}")
        if signals not in ("array", "list"):
            raise ValueError(f"signals must be 'array' or 'list', got {signals!r}")
        self.signals = signals
        self._lists = False          # True while generating the hot-path functions in list mode
        self.subsystems = subs
        self.jump_tol = float(jump_tol)
        self._jumpers_memo = None          # (key, (inputs, D guard values)) kept by the last _jump
        self._by_name = by_name
        N = len(subs)

        # ---- layout ------------------------------------------------------------------
        offsets = np.cumsum([0] + [s.state_dim for s in subs])
        self._n_states = int(offsets[-1])
        self._slices = tuple(slice(int(offsets[k]), int(offsets[k + 1])) for k in range(N))
        self._counters = tuple(self._n_states + k for k in range(N))
        names = [f"{s.name}.{sn}" for s in subs for sn in s.state_names] + [f"{s.name}.j" for s in subs]

        # ---- connections ---------------------------------------------------------------
        if isinstance(connections, Mapping):
            pairs = [(src, dst) for dst, src in connections.items()]
        else:
            pairs = []
            for item in connections:
                if isinstance(item, str) or len(item) != 2:
                    raise WiringError(f"a connection must be a (source, destination) pair, got {item!r}")
                pairs.append(tuple(item))
        src_sub = [np.full(s.input_dim, -1) for s in subs]     # per input component: source subsystem
        src_idx = [np.full(s.input_dim, -1) for s in subs]     # ... and source output component
        src_label = [[None] * s.input_dim for s in subs]
        resolved = []
        for src_spec, dst_spec in pairs:
            src = _resolve(src_spec, "source", subs, by_name)
            dst = _resolve(dst_spec, "destination", subs, by_name)
            if src.idx.size != dst.idx.size:
                raise WiringError(f"{src.label} ({src.idx.size} value{'s' * (src.idx.size != 1)}) cannot drive "
                                  f"{dst.label} ({dst.idx.size} value{'s' * (dst.idx.size != 1)})")
            for c_dst, c_src in zip(dst.idx, src.idx):
                if src_sub[dst.sub][c_dst] >= 0:
                    dname = subs[dst.sub]
                    raise WiringError(f"{dname.name}.u[{c_dst}] ({dname.input_names[c_dst]}) is driven twice: "
                                      f"by {src_label[dst.sub][c_dst]} and by {src.label}")
                src_sub[dst.sub][c_dst] = src.sub
                src_idx[dst.sub][c_dst] = c_src
                src_label[dst.sub][c_dst] = src.label
            resolved.append((src.label, dst.label))
        missing = [f"{s.name}.u[{c}] ({s.input_names[c]})" for k, s in enumerate(subs)
                   for c in range(s.input_dim) if src_sub[k][c] < 0]
        if missing:
            raise WiringError("unconnected input" + ("s" if len(missing) > 1 else "") + ": " + ", ".join(missing))
        self.connections = tuple(resolved)
        self._inputs = tuple(_pieces(src_sub[k], src_idx[k]) for k in range(N))

        # ---- evaluation order of feedthrough outputs -----------------------------------
        feeds = {k: sorted({p[0] for p in self._inputs[k]}) for k in range(N)}   # k reads outputs of ...
        self._topo = self._order_feedthrough(feeds)
        self.output_order = tuple(subs[k].name for k in self._needed_outputs(range(N)))

        # ---- sets ----------------------------------------------------------------------
        c_parts = [k for k, s in enumerate(subs) if s.flow_set.constant is not True]
        d_parts = [k for k, s in enumerate(subs) if s.jump_set.constant is not False]
        self._guard_info = {}
        for k in set(c_parts) | set(d_parts):
            for which in ("flow", "jump"):
                S = getattr(subs[k], f"{which}_set")
                if S.constant is None:
                    self._guard_info[(k, which)] = self._guard_call(S)
        self._d_parts = tuple(d_parts)

        # ---- code generation -----------------------------------------------------------
        ns = {"_empty": np.empty, "_cat": np.concatenate, "_E": _EMPTY, "_EL": [], "_int": int, "_max": max,
              "_min": min, "_fromiter": np.fromiter, "_float": float, "_ZC": (0.0,) * N, "_A": np.array,
              "_L": _as_list}
        for k, s in enumerate(subs):
            ns[f"_f{k}"] = s.flow_map
            ns[f"_h{k}"] = getattr(s, "_output_of_u", None) or s.output
            for which in ("flow", "jump"):
                info = self._guard_info.get((k, which))
                if info is not None:
                    ns[f"_{which[0]}g{k}"] = info[0]
        for k, s_ in enumerate(subs):
            ns[f"_Z{k}"] = (0.0,) * s_.state_dim
        src = []
        self._lists = signals == "list"     # the flow map and the guards: the hot path
        flow_subs = [k for k, s in enumerate(subs) if s.state_dim > 0 and s.flow_map is not None]
        src += self._gen_function("_flow", [k for k in flow_subs if subs[k].flow_arity > 1],
                                  self._flow_body(flow_subs), x_subs=flow_subs)
        if any(subs[k].flow_set.constant is False for k in c_parts):
            C = nowhere
        elif c_parts:
            src += self._gen_function("_guard_c", [k for k in c_parts if self._guard_info[(k, "flow")][2]],
                                      self._guard_body(c_parts, "flow"), x_subs=c_parts)
            C = None
        else:
            C = everywhere
        if any(subs[k].jump_set.constant is True for k in d_parts):
            D = everywhere
        elif d_parts:
            src += self._gen_function("_guard_d", [k for k in d_parts if self._guard_info[(k, "jump")][2]],
                                      self._guard_body(d_parts, "jump"), x_subs=d_parts)
            D = None
        else:
            D = nowhere
        self._lists = False                  # jumps, inputs(), outputs(): arrays, off the hot path
        all_inputs = [k for k, s in enumerate(subs) if s.input_dim > 0]
        src += self._gen_function("_all_inputs", all_inputs,
                                  [f"    return ({''.join(self._u_expr(k) + ', ' for k in range(N))})"],
                                  x_subs=[])
        self.source = "\n".join(src) + "\n"
        code = compile(self.source, f"<composite {name!r}: generated maps>", "exec")
        exec(code, ns)   # noqa: S102 - our own generated text; user callables are passed by reference only
        self._flow_fn = ns["_flow"]
        self._all_inputs_fn = ns["_all_inputs"]
        if C is None:
            C = _CompositeSet(ns["_guard_c"], [(k, subs[k].flow_set) for k in c_parts], self, "flow", max)
        if D is None:
            D = _CompositeSet(ns["_guard_d"], [(k, subs[k].jump_set) for k in d_parts], self, "jump", min)

        super().__init__(self._flow_fn, self._jump, flow_set=C, jump_set=D, state_names=names, name=name)

    # ---- construction helpers ----------------------------------------------------------
    def _order_feedthrough(self, feeds):
        """Topological order of the feedthrough blocks (producers first); refuse a cycle.

        Iterative depth-first search, so long chains need no recursion depth.
        """
        subs = self.subsystems
        order, state = [], {}
        for root in (k for k, s in enumerate(subs) if s.feedthrough):
            if state.get(root) == "done":
                continue
            path = [root]                     # consumers; path[i + 1] feeds path[i]
            todo = [iter([p for p in feeds[root] if subs[p].feedthrough])]
            state[root] = "active"
            while todo:
                nxt = next(todo[-1], None)
                if nxt is None:
                    done = path.pop()
                    todo.pop()
                    state[done] = "done"
                    order.append(done)
                    continue
                if state.get(nxt) == "done":
                    continue
                if state.get(nxt) == "active":
                    cycle = path[path.index(nxt):] + [nxt]
                    cycle = cycle[::-1]               # signal flow: producer -> consumer
                    text = " -> ".join(f"{subs[a].name}.y -> {subs[b].name}.u" for a, b in zip(cycle, cycle[1:]))
                    raise AlgebraicLoopError(f"algebraic loop: {text}")
                state[nxt] = "active"
                path.append(nxt)
                todo.append(iter([p for p in feeds[nxt] if subs[p].feedthrough]))
        return tuple(order)

    @staticmethod
    def _guard_call(S):
        """(callable, how to call it, uses u) for a subsystem set that is not constant."""
        if isinstance(S, Sublevel):
            n = _arity(S.h, "guard", (1, 2, 3))
            return S.h, n, n > 1
        uses_u = any(_arity(a.h, "guard", (1, 2, 3)) > 1 for a in S.atoms())
        return S.guard(), 3, uses_u

    def _u_expr(self, k):
        s = self.subsystems[k]
        if self._lists and not s.lists:
            self._lists = False                   # an array block in a list composite
            try:
                return "_E" if s.input_dim == 0 else f"_A({self._list_u_expr(k)})"
            finally:
                self._lists = True
        return self._list_u_expr(k) if self._lists else self._array_u_expr(k)

    def _list_u_expr(self, k):
        return self._array_u_expr(k, lists=True)

    def _array_u_expr(self, k, lists=None):
        lists = self._lists if lists is None else lists
        s = self.subsystems[k]
        if s.input_dim == 0:
            return "_EL" if lists else "_E"
        parts = []
        for (p, a, b) in self._inputs[k]:
            whole = a == 0 and b == self.subsystems[p].output_dim
            parts.append(f"y{p}" if whole else f"y{p}[{a}:{b}]")
        if len(parts) == 1:
            return parts[0]
        if lists:
            return "(" + " + ".join(parts) + ")"
        return f"_cat(({', '.join(parts)},))"

    def _x_expr(self, k):
        s = self.subsystems[k]
        if not s.state_dim:
            return "_EL" if (self._lists and s.lists) else "_E"
        return f"_A(x{k})" if (self._lists and not s.lists) else f"x{k}"

    def _needed_outputs(self, input_subs):
        """Subsystems whose outputs must be evaluated to form the inputs of ``input_subs``, in order."""
        need, stack = set(), list(input_subs)
        while stack:
            k = stack.pop()
            for (p, _, _) in self._inputs[k]:
                if p not in need:
                    need.add(p)
                    if self.subsystems[p].feedthrough:
                        stack.append(p)
        plain = [k for k in range(len(self.subsystems)) if k in need and not self.subsystems[k].feedthrough]
        return plain + [k for k in self._topo if k in need]

    def _gen_function(self, fname, input_subs, body, x_subs=None):
        """Source of ``def fname(x, t, j)``: slices, outputs for ``input_subs``' inputs, then ``body``."""
        subs = self.subsystems
        outs = self._needed_outputs(input_subs)
        x_needed = set(input_subs if x_subs is None else x_subs) | set(outs)
        lines = [f"def {fname}(x, t, j):"]
        if self._lists and any(subs[k].state_dim for k in x_needed):
            lines.append("    xl = x.tolist()")
        src = "xl" if self._lists else "x"
        for k in sorted(x_needed):
            if subs[k].state_dim:
                sl = self._slices[k]
                lines.append(f"    x{k} = {src}[{sl.start}:{sl.stop}]")
        for k in outs:
            s = subs[k]
            # an array block in a list composite gives a list; a list block (lists=True) in an
            # array composite (or an array path of a list composite) gives an array
            wrap = ("_L" if not s.lists else "") if self._lists else ("_A" if s.lists else "")
            if s.output is None:
                lines.append(f"    y{k} = x{k}")
            elif getattr(s, "_output_of_u", None) is not None:
                lines.append(f"    y{k} = {wrap}(_h{k}({self._u_expr(k)}))")
            elif s.feedthrough:
                lines.append(f"    y{k} = {wrap}(_h{k}({self._x_expr(k)}, {self._u_expr(k)}))")
            else:
                lines.append(f"    y{k} = {wrap}(_h{k}({self._x_expr(k)}))")
        return lines + body + [""]

    def _call(self, fn, arity, k):
        args = [self._x_expr(k), self._u_expr(k), "t", f"_int(x[{self._counters[k]}] + 0.5)"][:arity]
        return f"{fn}{k}({', '.join(args)})"

    def _flow_body(self, flow_subs):
        subs = self.subsystems
        if self._lists:
            # each block returns a sequence of floats, unpacked into one list display; one array
            # is built at the end (fromiter: the same float64 values as np.array, at less cost)
            parts = [f"*{self._call('_f', s.flow_arity, k)}" if k in flow_subs else f"*_Z{k}"
                     for k, s in enumerate(subs) if s.state_dim]
            return [f"    return _fromiter([{', '.join(parts + ['*_ZC'])}], _float)"]
        lines = [f"    dx = _empty({self._n_states + len(subs)})"]
        for k in flow_subs:
            sl = self._slices[k]
            lines.append(f"    dx[{sl.start}:{sl.stop}] = {self._call('_f', subs[k].flow_arity, k)}")
        held = [k for k, s in enumerate(subs) if s.state_dim > 0 and s.flow_map is None]
        for k in held:
            sl = self._slices[k]
            lines.append(f"    dx[{sl.start}:{sl.stop}] = 0.0")
        lines.append(f"    dx[{self._n_states}:] = 0.0")
        lines.append("    return dx")
        return lines

    def _guard_body(self, parts, which):
        calls = []
        for k in parts:
            fn, how, _ = self._guard_info[(k, which)]
            args = [self._x_expr(k), self._u_expr(k), "t"][:how]
            if how == 1:
                args = [self._x_expr(k)]
            calls.append(f"_{which[0]}g{k}({', '.join(args)})")
        if len(calls) == 1:
            return [f"    return {calls[0]}"]
        return [f"    return {'_max' if which == 'flow' else '_min'}({', '.join(calls)})"]

    # ---- the jump map (rare: a plain loop is fine) -------------------------------------
    def _sub_guard(self, k, which, xk, uk, t):
        fn, how, _ = self._guard_info[(k, which)]
        return float(fn(xk) if how == 1 else fn(xk, uk) if how == 2 else fn(xk, uk, t))

    def _jumpers(self, x, t, j, tol, keep=False):
        """``(inputs, jumpers)`` at ``x``: every subsystem's input and the subsystems that jump (in
        their own D within ``tol``; if none is, those nearest to it). :meth:`_jump` and
        :meth:`jump_label` share it, so the solver's label of a jump does not evaluate the inputs
        and guards a second time: :meth:`_jump` keeps the inputs and guard values (``keep``) and
        the next call takes them (only if at the same ``x, t, j``; its ``tol`` may differ, e.g. the
        solver's ``set_tol``)."""
        x = np.asarray(x, dtype=float)
        key = (x.tobytes(), float(t), int(j))
        memo, self._jumpers_memo = self._jumpers_memo, None
        if memo is not None and memo[0] == key:
            us, values = memo[1]
        else:
            subs = self.subsystems
            us = self._all_inputs_fn(x, t, j)
            values = [-math.inf if subs[k].jump_set.constant is True else
                      self._sub_guard(k, "jump", x[self._slices[k]], us[k], t) for k in self._d_parts]
        if keep:
            self._jumpers_memo = (key, (us, values))
        jumpers = [k for k, v in zip(self._d_parts, values) if v <= tol]
        if not jumpers and values:
            vmin = min(values)
            jumpers = [k for k, v in zip(self._d_parts, values) if v <= vmin + tol]
        return us, jumpers

    def _jump(self, x, t, j):
        subs = self.subsystems
        us, jumpers = self._jumpers(x, t, j, self.jump_tol, keep=True)
        out = np.array(x, dtype=float)
        for k in jumpers:
            s, sl, c = subs[k], self._slices[k], self._counters[k]
            xk = x[sl]
            jk = int(round(x[c]))
            try:
                xp = s.jump(xk, us[k], t, jk)
            except Exception as exc:   # noqa: BLE001 - the user's exception, with a note naming the block (PEP 678)
                _add_note(exc, f"{s.name}: jump_map failed at t={t}, x={xk.tolist()}")
                raise
            if xp.shape != (s.state_dim,):
                raise ValueError(f"{s.name}: jump_map returned shape {xp.shape}, expected ({s.state_dim},)")
            out[sl] = xp
            out[c] = jk + 1
        return out

    def jump_label(self, x, t=0.0, j=0, tol=None):
        """The names of the subsystems in their jump sets at ``x`` to within ``tol``, joined by " & ".

        With the default ``tol`` (:attr:`jump_tol`) these are the subsystems :meth:`_jump` jumps; a
        larger ``tol`` (the solver passes its ``set_tol``) may name a subsystem that is near its
        jump set but does not jump.

        A subsystem with a ``jump_label`` callable is named ``"name.part"`` for each part it reports.
        """
        x = np.asarray(x, dtype=float)
        tol = self.jump_tol if tol is None else tol
        us, jumpers = self._jumpers(x, t, j, tol)
        subs = self.subsystems
        parts = []
        for k in jumpers:
            s = subs[k]
            inner = ""
            if getattr(s, "jump_label", None) is not None:
                try:
                    inner = str(s.jump_label(x[self._slices[k]], us[k]))
                except Exception:  # noqa: BLE001 - a label is never worth a failed run
                    inner = ""
            parts += [f"{s.name}.{p}" for p in inner.split(" & ") if p] or [s.name]
        return " & ".join(parts)

    # ---- public helpers ----------------------------------------------------------------
    def _index(self, name):
        try:
            return self._by_name[name]
        except KeyError:
            raise WiringError(f"no subsystem named {name!r}; subsystems are {', '.join(self._by_name)}") from None

    def slice(self, name):
        """The slice of subsystem ``name``'s state in the composite state."""
        return self._slices[self._index(name)]

    def counter_index(self, name):
        """Position of subsystem ``name``'s jump counter in the composite state."""
        return self._counters[self._index(name)]

    def subsystem(self, name):
        """The :class:`HybridSubsystem` named ``name``."""
        return self.subsystems[self._index(name)]

    def initial_state(self, states=None, /, **by_name):
        """Composite ``x0`` from per-subsystem states; counters start at 0.

        ``composite.initial_state(plant=[1, 0], zoh=[0, 0.1])`` or with a dict.
        Every subsystem with state must be given.
        """
        given = dict(states or {}, **by_name)
        for key in given:
            self._index(key)
        x0 = np.zeros(self.dimension)
        for k, s in enumerate(self.subsystems):
            if s.state_dim == 0:
                continue
            if s.name not in given:
                raise WiringError(f"initial_state: no state given for {s.name} ({s.state_dim} values: "
                                  f"{', '.join(s.state_names)})")
            v = np.asarray(given[s.name], dtype=float).reshape(-1)
            if v.size != s.state_dim:
                raise WiringError(f"initial_state: {s.name} has {s.state_dim} states "
                                  f"({', '.join(s.state_names)}), got {v.size} values")
            x0[self._slices[k]] = v
        return x0

    def split(self, x):
        """``{name: state}`` of a composite state ``x`` (shape (n,)) or of samples (shape (N, n))."""
        x = np.asarray(x)
        return {s.name: x[..., self._slices[k]] for k, s in enumerate(self.subsystems)}

    def jump_counts(self, x):
        """``{name: counter}`` of a composite state (or samples, as int arrays)."""
        x = np.asarray(x)
        return {s.name: np.rint(x[..., self._counters[k]]).astype(int) for k, s in enumerate(self.subsystems)}

    def inputs(self, x, t=0.0):
        """``{name: u}``: every subsystem's input at composite state ``x``."""
        us = self._all_inputs_fn(np.asarray(x, dtype=float), t, 0)
        return {s.name: np.asarray(u, dtype=float) for s, u in zip(self.subsystems, us)}

    def outputs(self, x, t=0.0):
        """``{name: y}``: every subsystem's output at composite state ``x``."""
        x = np.asarray(x, dtype=float)
        us = self._all_inputs_fn(x, t, 0)
        return {s.name: s.y(x[self._slices[k]], us[k]) for k, s in enumerate(self.subsystems)}

    def check_state(self, x0, what="x0"):
        """Validate ``x0`` and evaluate every block once at it, naming the block that misbehaves.

        :func:`hybrid.solve` calls this first, so a wrong output shape or a
        failing function is reported with the subsystem's name rather than as
        a shape error inside the flat flow map.
        """
        x = super().check_state(x0, what)
        subs = self.subsystems
        ys = {}
        for k in self._needed_outputs(range(len(subs))):
            s = subs[k]
            u = None
            if s.feedthrough:
                u = self._assemble(k, ys)
            try:
                y = s.output(x[self._slices[k]], u) if s.feedthrough else (
                    x[self._slices[k]] if s.output is None else s.output(x[self._slices[k]]))
            except Exception as exc:   # noqa: BLE001
                _add_note(exc, f"{s.name}: output failed at {what}")
                raise
            if self.signals == "list" and s.lists:
                if isinstance(y, np.ndarray) or not isinstance(y, list) or len(y) != s.output_dim:
                    raise ValueError(f"{s.name}: with signals='list' the output must return a list of "
                                     f"{s.output_dim} floats, got {type(y).__name__}")
                y = np.asarray(y, dtype=float)
            elif s.lists:
                # a block written on lists (lists=True) in an array composite: its list is converted
                if not isinstance(y, (list, tuple, np.ndarray)) or len(y) != s.output_dim:
                    raise ValueError(f"{s.name}: output must return {s.output_dim} floats (a list, since the "
                                     f"block declares lists=True), got {type(y).__name__}")
                y = np.asarray(y, dtype=float)
            elif not isinstance(y, np.ndarray) or y.shape != (s.output_dim,):
                shape = y.shape if isinstance(y, np.ndarray) else type(y).__name__
                raise ValueError(f"{s.name}: output must return a numpy array of shape ({s.output_dim},), "
                                 f"got {shape}")
            ys[k] = y
        for k, s in enumerate(subs):
            u = self._assemble(k, ys)
            xk = x[self._slices[k]]
            if s.state_dim and s.flow_map is not None:
                try:
                    d = s.flow(xk, u, float(0.0), 0)
                except Exception as exc:   # noqa: BLE001
                    _add_note(exc, f"{s.name}: flow_map failed at {what}")
                    raise
                if d.shape != (s.state_dim,):
                    raise ValueError(f"{s.name}: flow_map returned shape {d.shape}, expected ({s.state_dim},)")
            for which in ("flow", "jump"):
                if (k, which) in self._guard_info:
                    try:
                        v = self._sub_guard(k, which, xk, u, 0.0)
                    except Exception as exc:   # noqa: BLE001
                        _add_note(exc, f"{s.name}: {which}_set guard failed at {what}")
                        raise
                    if math.isnan(v):
                        raise ValueError(f"{s.name}: {which}_set guard is NaN at {what}")
        return x

    def _assemble(self, k, ys):
        s = self.subsystems[k]
        if s.input_dim == 0:
            return _EMPTY
        return np.concatenate([ys[p][a:b] for (p, a, b) in self._inputs[k]])

    def __repr__(self):
        names = ", ".join(s.name for s in self.subsystems)
        return f"<CompositeSystem {self.name}: [{names}], dimension {self.dimension}>"

    def input_sources(self, name):
        """The resolved wiring of subsystem ``name``'s input: ``((source, start, stop), ...)``.

        In input order, each entry is a run of consecutive output components of subsystem
        ``source`` (its name), ``source.y[start:stop]``, that drive the next ``stop - start``
        input components; ``()`` for a subsystem without input. The connections' labels
        (:attr:`connections`) resolved once, at construction: what :meth:`inputs` routes.
        """
        subs = self.subsystems
        return tuple((subs[p].name, a, b) for (p, a, b) in self._inputs[self._index(name)])


class _CompositeSet(Set):
    """The composite C (intersection) or D (union) of subsystem sets, as a :class:`hybrid.sets.Set`.

    ``guard()`` is the generated flat guard. ``atoms()`` are the subsystems'
    atoms lifted to the composite state (each evaluates its subsystem's input
    itself, unless its function takes only ``x``; the solver uses them only around
    jumps, for half-open triggering),
    and ``combine`` recombines atom values with each subsystem's own structure.
    """

    def __init__(self, guard, parts, composite, which, reduce):
        self._guard = guard
        self._parts = tuple(S for _, S in parts)
        self._reduce = reduce
        self._which = which
        atoms = []
        for k, S in parts:
            for a in S.atoms():
                atoms.append(_lift_atom(a, composite, k))
        self._atoms = tuple(atoms)
        self._label = (" & " if reduce is max else " | ").join(
            f"{composite.subsystems[k].name}.{which}_set" for k, _ in parts)

    def guard(self):
        return self._guard

    def atoms(self):
        return self._atoms

    def _combine(self, it):
        return self._reduce([S._combine(it) for S in self._parts])

    def __invert__(self):
        raise TypeError("the complement of a composite set is not supported")

    def __repr__(self):
        return f"({self._label})"


def _lift_atom(atom, composite, k):
    g = atom.guard()
    sl = composite._slices[k]
    if _arity(atom.h, "guard", (1, 2, 3)) == 1:
        # a function of x alone (as the generated guards recognise it): no inputs to compute
        def lifted(x, t, j):
            return g(x[sl], None, t)
    else:
        all_inputs = composite._all_inputs_fn

        def lifted(x, t, j):
            return g(x[sl], all_inputs(x, t, j)[k], t)

    lifted.__name__ = f"{composite.subsystems[k].name}.{atom.name}"
    return Sublevel(lifted, name=lifted.__name__)


def connect(subsystems, connections=(), *, name="composite", jump_tol=DEFAULT_TOL, signals="array"):
    """Connect subsystems output-to-input by name into one :class:`hybrid.HybridSystem`.

    Parameters
    ----------
    subsystems : sequence of HybridSubsystem, or dict name -> HybridSubsystem
        In the order of the state layout. Names must be unique.
    connections : mapping or sequence of pairs
        Either ``{destination: source}`` (each input has one source), e.g.
        ``{"controller.u": "plant.y", "plant.u": "controller.y"}``, or a list of
        ``(source, destination)`` pairs. An endpoint is ``"sub.y"`` / ``"sub.u"``
        (the whole port), ``"sub.y[k]"``, ``"sub.y[a:b]"`` (components) or
        ``"sub.<name>"`` (a named component). Widths must match; every input
        component must be driven exactly once; an output may drive any number
        of inputs. (Sums of signals are made with a :func:`memoryless` block.)
    name : str
    jump_tol : float
        Tolerance of the "is subsystem i in its D_i" test in the jump map.
    signals : {"array", "list"}
        How the generated flow map and guards (the solver's hot path) pass states, inputs and
        outputs: numpy arrays (default), or Python lists of floats, which for small blocks
        written on floats roughly halves the cost of a call (numpy's per-call overhead
        dominates at a few dozen states). Blocks made with ``HybridSubsystem(..., lists=True)``
        then get lists in the hot path and arrays elsewhere (jumps, ``inputs``, ``outputs``), so
        they must accept any sequence, and their outputs must return lists; other blocks (the
        ready-made ones among them) keep getting arrays, converted for them.

    Returns
    -------
    CompositeSystem

    Raises
    ------
    WiringError
        Unknown subsystem or port, mismatched widths, inputs driven twice or
        not at all.
    AlgebraicLoopError
        A cycle through feedthrough outputs.

    Examples
    --------
    >>> import numpy as np, hybrid
    >>> from hybrid.composite import connect, linear_system, zero_order_hold, memoryless
    >>> plant = linear_system([[0.0]], [[1.0]], [[1.0]], name="plant")          # x' = u
    >>> zoh = zero_order_hold(0.5, 1, name="zoh")
    >>> ctrl = memoryless(lambda u: -u, 1, 1, name="ctrl")
    >>> loop = connect([plant, zoh, ctrl],
    ...                {"zoh.u": "plant.y", "ctrl.u": "zoh.y", "plant.u": "ctrl.y"})
    >>> loop.state_names
    ('plant.x', 'zoh.z', 'zoh.tau', 'plant.j', 'zoh.j', 'ctrl.j')
    >>> sol = hybrid.solve(loop, loop.initial_state(plant=[1.0], zoh=[0.0, 0.5]), (0.0, 2.0))
    >>> [round(float(t), 12) for t in sol.jump_times]
    [0.0, 0.5, 1.0, 1.5]
    >>> round(float(sol.x_final[0]), 9)    # x_{k+1} = (1 - T) x_k, four periods
    0.0625
    """
    return CompositeSystem(subsystems, connections, name=name, jump_tol=jump_tol, signals=signals)
