"""Solutions on hybrid time domains.

A hybrid time domain is a union of intervals ``[t_j, t_{j+1}] x {j}``. A
:class:`HybridSolution` stores its samples as arrays ``t``, ``j``, ``x`` in
time order; a jump at time ``t_k`` shows as two consecutive samples with the
same ``t`` and ``j`` raised by one. Everything is read-only.
"""

from __future__ import annotations

import enum
from bisect import bisect_left
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.integrate import OdeSolution

__all__ = ["TerminationCause", "FlowSegment", "HybridSolution"]


class TerminationCause(enum.Enum):
    """Why a solution ended."""

    #: t reached the end of t_span.
    T_END = "T_END"
    #: j reached j_max.
    J_END = "J_END"
    #: the state is in neither C nor D (or the flow leaves C at once outside D).
    NOT_IN_C_OR_D = "NOT_IN_C_OR_D"
    #: too many jumps with too little flow between them (Zeno or chattering).
    ZENO = "ZENO"
    #: finite-time escape: the state grew without bound (by more than 1e6 over its scale) before it
    #: became non-finite or the ODE solver's step size collapsed.
    BLOWUP = "BLOWUP"
    #: the ODE solver failed (its message is kept).
    SOLVER_FAILED = "SOLVER_FAILED"
    #: the flow or jump map returned NaN or inf at a state that was not escaping (no finite-time blow-up).
    NONFINITE = "NONFINITE"
    #: the step size collapsed: the flow stopped making progress in time (e.g. chattering on a
    #: discontinuity of the flow map), with time and state in the message.
    STALL = "STALL"
    #: the solver took ``max_steps`` steps in total without another cause ending the run.
    STEP_LIMIT = "STEP_LIMIT"
    #: the ``stop`` condition given to :func:`hybrid.solve` held (a terminal condition chosen by
    #: the user, not a failure).
    STOPPED = "STOPPED"

    def __str__(self):
        return self.value

    @property
    def is_failure(self):
        """True for ZENO, BLOWUP, SOLVER_FAILED, NONFINITE, STALL and STEP_LIMIT (not STOPPED)."""
        return self not in (TerminationCause.T_END, TerminationCause.J_END, TerminationCause.NOT_IN_C_OR_D,
                            TerminationCause.STOPPED)


def _frozen(a):
    a = np.asarray(a)
    a.setflags(write=False)
    return a


def _rk_parts(d):
    """``(Q, t_old, h, y_old)`` of one step's explicit Runge-Kutta dense output ``d`` (scipy's
    ``RkDenseOutput``: ``y_old + h Q [x, x^2, ...]`` with ``x = (t - t_old) / h``; ``t_old`` as a
    float, ``h`` as scipy keeps it), or None for any other interpolant (or a scipy whose
    interpolant keeps other attributes: then it is called as it is)."""
    Q = getattr(d, "Q", None)
    if Q is None or type(d).__name__ != "RkDenseOutput":
        return None
    try:
        return Q, float(d.t_old), d.h, d.y_old
    except AttributeError:
        return None


def _poly_evaluator(d, parts=None):
    """A scalar-time evaluator of one step's explicit Runge-Kutta dense output ``d``, or None for
    any other interpolant (``parts``: :func:`_rk_parts` of ``d`` where the caller has them).

    scipy builds the power vector with ``np.tile`` and ``cumprod`` on every call; this forms it
    by the same products in floats and takes the same ``Q.dot``, so it returns the interpolant's
    floats (tests/hybrid/test_solution.py checks) at about a third of the cost."""
    parts = _rk_parts(d) if parts is None else parts
    if parts is None:
        return None
    Q, t_a, h, y_old = parts
    h_f = float(h)
    order = Q.shape[1]
    dot, powers, empty = Q.dot, range(order), np.empty

    def ev(t):
        x = (t - t_a) / h_f
        p = empty(order)
        acc = 1.0
        for k in powers:
            acc *= x
            p[k] = acc
        return y_old + h * dot(p)     # Q.dot(p): the BLAS gemv of Q @ p, with less call overhead
    return ev


@dataclass(frozen=True)
class FlowSegment:
    """One flow interval ``[t_start, t_end] x {j}``.

    Attributes
    ----------
    j : int
    t : ndarray, shape (m,)
        Sample times (solver steps and the end point).
    x : ndarray, shape (m, n)
    dense : scipy.integrate.OdeSolution or None
        Continuous interpolant over ``[t_start, t_end]`` (None for a
        zero-length flow or when dense output was not requested).
    """

    j: int
    t: np.ndarray
    x: np.ndarray
    dense: object = None

    @property
    def t_start(self):
        """Start time of the flow interval."""
        return float(self.t[0])

    @property
    def t_end(self):
        """End time of the flow interval."""
        return float(self.t[-1])

    @property
    def length(self):
        """Flow time ``t_end - t_start`` (0 for an instantaneous visit)."""
        return float(self.t[-1] - self.t[0])

    def __call__(self, t):
        """State at time(s) ``t`` in ``[t_start, t_end]``, shape (n,) or (len(t), n).

        One time given as a Python ``float`` or ``int`` (``numpy.float64`` is a float) inside the
        interval of a segment whose dense output is a :class:`scipy.integrate.OdeSolution` goes
        straight to the interpolant of its step, found by bisection on the solution's step times
        (:attr:`_steps`): the interpolant the general path (check, clip, ``dense(t)``) picks,
        called with the same ``t``, so the same floats at a fraction of the cost, for callers that
        evaluate one time after another (root finding along a flow, metrics). Everything else
        takes the general path: arrays (a 0-d one too), a time outside the interval, the time
        zero, no dense output, or another kind of dense output.
        """
        if isinstance(t, (float, int)):
            steps = self._steps
            if steps is not None:
                s = float(t)
                ts, interps, evs, lo, hi = steps
                # a zero takes the general path (a precaution: whether clipping -0.0 to a bound 0.0
                # keeps its sign is numpy's choice)
                if lo <= s <= hi and s != 0.0:
                    i = bisect_left(ts, s) - 1          # OdeSolution: searchsorted(side="left") - 1
                    last = len(interps) - 1
                    i = 0 if i < 0 else (last if i > last else i)
                    ev = evs[i]
                    if ev is None:
                        ev = evs[i] = _poly_evaluator(interps[i]) or interps[i]
                    return ev(s)
        t_arr = np.asarray(t, dtype=float)
        lo, hi = self.t[0], self.t[-1]
        span = max(abs(lo), abs(hi), 1.0) * 1e-12
        if np.any(t_arr < lo - span) or np.any(t_arr > hi + span):
            raise ValueError(f"t={t} is outside the flow interval [{lo}, {hi}] of j={self.j}")
        if self.dense is None:
            if self.t.size == 1:
                return np.broadcast_to(self.x[0], t_arr.shape + self.x.shape[1:]).copy()
            out = np.stack([np.interp(t_arr, self.t, self.x[:, k]) for k in range(self.x.shape[1])], axis=-1)
            return out
        out = self.dense(np.clip(t_arr, lo, hi))
        return out.T if t_arr.ndim else out

    def __getstate__(self):
        # pickles and copies leave out the one-time path's table (rebuilt on the first call)
        state = dict(self.__dict__)
        state.pop("_steps", None)
        return state

    @cached_property
    def _steps(self):
        """``(step times, interpolants, evaluators, t_start, t_end)`` of the dense output for the
        one-time path of :meth:`__call__` (step times as a list of floats, for
        :func:`bisect.bisect_left`; an interpolant's evaluator, :func:`_poly_evaluator`, is made
        on its first call),
        or None: no dense output, or not an ascending :class:`scipy.integrate.OdeSolution` that
        picks the lower step at a step time (``alt_segment=False``; scipy before 1.12 has no
        ``side`` and always does). Built on the first call.

        It reads ``OdeSolution``'s attributes ``ts_sorted``, ``interpolants``, ``ascending`` and
        ``side``, which scipy does not document, and repeats the step choice of its
        ``_call_single``; tests/hybrid/test_solution.py checks that the one-time path gives the
        general path's floats, so a scipy that changes either fails there."""
        d = self.dense
        if type(d) is not OdeSolution or d.ascending is not True or getattr(d, "side", "left") != "left":
            return None
        ts = np.asarray(d.ts_sorted, dtype=float).tolist()
        interps = d.interpolants
        if not interps or len(ts) != len(interps) + 1:
            return None
        return ts, interps, [None] * len(interps), float(self.t[0]), float(self.t[-1])


def _check_domain(t, j_in, j):
    """ValueError unless (t, j) samples a hybrid time domain: t finite and non-decreasing, j whole
    numbers, each step of j 0 or 1, and a step of 1 (a jump) at one t."""
    if not np.all(np.isfinite(t)):
        raise ValueError(f"t must be finite; sample {int(np.argmin(np.isfinite(t)))} is "
                         f"{float(t[~np.isfinite(t)][0])!r}")
    if j_in.dtype.kind not in "iub" and not np.array_equal(j_in, j):
        raise ValueError("j must hold whole numbers (the jump counter)")
    if t.size < 2:
        return
    dt, dj = np.diff(t), np.diff(j)
    for bad, what in ((dt < 0, "t decreases"), ((dj != 0) & (dj != 1), "j must stay or rise by 1"),
                      ((dj == 1) & (dt != 0), "a jump (j + 1) must be two samples at one t")):
        if bad.any():
            k = int(np.argmax(bad)) + 1
            raise ValueError(f"not a hybrid time domain: {what} at sample {k} "
                             f"(t {float(t[k - 1])!r} -> {float(t[k])!r}, j {int(j[k - 1])} -> {int(j[k])})")


class HybridSolution:
    """A solution of a hybrid system on a hybrid time domain.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times, non-decreasing.
    j : ndarray of int, shape (N,)
        Jump counter at each sample, non-decreasing.
    x : ndarray, shape (N, n)
        States; ``x[k]`` is the state at ``(t[k], j[k])``.
    termination : TerminationCause
    message : str
        Human-readable reason, with time and state for failures.
    segments : tuple of FlowSegment
        One per value of j, in order.
    nfev : int
        Flow-map evaluations made by the ODE solver.
    nsteps : int
        Accepted ODE solver steps.
    jump_labels : tuple of str
        One per jump: which part of D it was for (the satisfied atoms' names; for a composite
        system the subsystems that jumped; ``"zeno completion"`` for an ``on_zeno`` jump).
    state_units : tuple of str or None
        One unit per state (from ``HybridSystem(state_units=...)``), used on plot axes.
    time_unit : str or None
        The unit of t (from ``HybridSystem(time_unit=...)``).
    zeno_time : float or None
        For a ZENO termination, the estimated accumulation time ``t*``.

    Build one from plain arrays (HyEQ: ``HybridArc(t, j, x)``) with
    ``HybridSolution(t, j, x)`` or :meth:`from_arrays`; the segments are then
    cut from the samples (no dense output), termination defaults to T_END.
    """

    __slots__ = ("t", "j", "x", "termination", "message", "segments", "state_names",
                 "nfev", "nsteps", "jump_labels", "state_units", "time_unit", "zeno_time", "_jump_idx",
                 "_resume_h", "_resume_L", "__weakref__")

    def __init__(self, t, j, x, termination=TerminationCause.T_END, message="", segments=None, state_names=None,
                 nfev=0, nsteps=0, *, jump_labels=None, state_units=None, time_unit=None, zeno_time=None):
        t = np.asarray(t, dtype=float)
        j_in = np.asarray(j)
        j = j_in.astype(int)
        x = np.asarray(x, dtype=float)
        if x.ndim == 1:
            x = x.reshape(-1, 1)
        if t.ndim != 1 or j.ndim != 1 or x.ndim != 2:
            raise ValueError(f"t and j must be 1-D and x 1-D or 2-D, got shapes {t.shape}, {j.shape}, {x.shape}")
        if not (t.shape[0] == j.shape[0] == x.shape[0]):
            raise ValueError("t, j and x must have the same number of samples")
        if t.size == 0:
            raise ValueError("a hybrid solution needs at least one sample")
        if segments is None:
            _check_domain(t, j_in, j)
            segments = _cut_segments(t, j, x)
        object.__setattr__(self, "t", _frozen(t))
        object.__setattr__(self, "j", _frozen(j))
        object.__setattr__(self, "x", _frozen(x))
        object.__setattr__(self, "termination", TerminationCause(termination))
        object.__setattr__(self, "message", str(message))
        object.__setattr__(self, "segments", tuple(segments))
        object.__setattr__(self, "state_names", None if state_names is None else tuple(state_names))
        object.__setattr__(self, "nfev", int(nfev))
        object.__setattr__(self, "nsteps", int(nsteps))
        idx = np.nonzero(np.diff(j) > 0)[0] + 1 if j.size > 1 else np.zeros(0, dtype=int)
        object.__setattr__(self, "_jump_idx", _frozen(idx))
        labels = tuple(str(v) for v in jump_labels) if jump_labels is not None else ("",) * idx.size
        object.__setattr__(self, "jump_labels", labels)
        object.__setattr__(self, "state_units", None if state_units is None else tuple(state_units))
        object.__setattr__(self, "zeno_time", None if zeno_time is None else float(zeno_time))
        object.__setattr__(self, "time_unit", None if time_unit is None else str(time_unit))
        object.__setattr__(self, "_resume_h", None)
        object.__setattr__(self, "_resume_L", None)

    @classmethod
    def from_arrays(cls, t, j, x, *, state_names=None, state_units=None, termination=TerminationCause.T_END,
                    message="built from arrays"):
        """A solution from plain arrays ``t`` (N,), ``j`` (N,) and ``x`` (N, n) (HyEQ ``HybridArc``).

        A jump is two consecutive samples with the same t and j raised by one.
        """
        return cls(t, j, x, termination, message, None, state_names, state_units=state_units)

    def __setattr__(self, name, value):
        raise AttributeError("HybridSolution is immutable")

    def __delattr__(self, name):
        raise AttributeError("HybridSolution is immutable")

    # -- jumps -----------------------------------------------------------------------
    @property
    def jump_indices(self):
        """Indices k with ``j[k] = j[k-1] + 1``: ``x[k-1]`` is before and ``x[k]`` after the jump."""
        return self._jump_idx

    @property
    def jump_times(self):
        """Times of the jumps, in order (repeated for several jumps at one time)."""
        return _frozen(self.t[self._jump_idx])

    @property
    def jump_count(self):
        """Number of jumps, ``j[-1] - j[0]``."""
        return int(self.j[-1] - self.j[0]) if self.j.size else 0

    @property
    def pre_jump_states(self):
        """States just before each jump, shape (jump_count, n)."""
        return _frozen(self.x[self._jump_idx - 1])

    @property
    def post_jump_states(self):
        """States just after each jump, shape (jump_count, n)."""
        return _frozen(self.x[self._jump_idx])

    # -- flows -----------------------------------------------------------------------
    @property
    def flow_lengths(self):
        """Length of each flow interval ``t_{j+1} - t_j``, one per segment (right for any t0)."""
        return _frozen(np.array([s.length for s in self.segments]))

    @property
    def shortest_flow_length(self):
        """Length of the shortest flow interval (HyEQ ``shortest_flow_length``)."""
        return float(np.min(self.flow_lengths))

    @property
    def longest_flow_length(self):
        """Length of the longest flow interval (HyEQ ``longest_flow_length``)."""
        return float(np.max(self.flow_lengths))

    @property
    def total_flow_time(self):
        """Time from the first sample to the last (jumps take none)."""
        return float(self.t[-1] - self.t[0])

    # -- ends --------------------------------------------------------------------------
    @property
    def t_final(self):
        """Time of the last sample."""
        return float(self.t[-1])

    @property
    def j_final(self):
        """Jump counter of the last sample."""
        return int(self.j[-1])

    @property
    def x_final(self):
        """State of the last sample (after any jump at the end)."""
        return self.x[-1]

    @property
    def success(self):
        """True unless the run ended in a failure cause (see :attr:`TerminationCause.is_failure`)."""
        return not self.termination.is_failure

    # -- access ------------------------------------------------------------------------
    def segment(self, j):
        """The flow segment with jump counter ``j``."""
        j0 = int(self.j[0])
        k = int(j) - j0
        if not 0 <= k < len(self.segments):
            raise IndexError(f"j={j} is outside the solution's jumps [{j0}, {j0 + len(self.segments) - 1}]")
        return self.segments[k]

    def select(self, j):
        """``(t, x)`` samples of the flow interval with jump counter ``j`` (and only that).

        For ranges of t and j, see :meth:`restrict`.
        """
        s = self.segment(j)
        return s.t, s.x

    def __getitem__(self, j):
        return self.segment(j)

    def interpolate(self, t, j=None):
        """State at hybrid time ``(t, j)``.

        If ``j`` is omitted, the latest ``j`` whose flow interval contains ``t``
        is used (the state after all jumps at ``t``). ``t`` may be a sequence of times:
        the states are then the rows of an array ``(len(t), n)`` (each time looked up alone).
        """
        if np.ndim(t) > 0:
            ts = np.asarray(t, dtype=float).ravel()
            if ts.size == 0:
                return np.empty((0, self.x.shape[1]))
            return np.array([self.interpolate(float(tk), j) for tk in ts]).reshape(ts.size, -1)
        t = float(t)
        if j is None:
            candidates = [s for s in self.segments if s.t_start <= t <= s.t_end]
            if not candidates:
                raise ValueError(f"t={t} is outside the solution's time span [{self.t[0]}, {self.t[-1]}]")
            return candidates[-1](t)
        return self.segment(j)(t)

    def restrict(self, t=None, j=None):
        """The part of the solution with ``t`` in ``[a, b]`` and ``j`` in ``[k, l]`` (HyEQ ``HybridArc.restrict``).

        Parameters
        ----------
        t : (float, float), optional
        j : (int, int) or int, optional
            Inclusive bounds; a single int keeps one flow interval.

        Returns
        -------
        HybridSolution
            Samples only (segments are cut from them, without dense output).
        """
        keep = np.ones(self.t.size, dtype=bool)
        if t is not None:
            a, b = (float(v) for v in t)
            if b < a:
                raise ValueError(f"t must be (a, b) with a <= b, got {t!r}")
            keep &= (self.t >= a) & (self.t <= b)
        if j is not None:
            k, l = (j, j) if isinstance(j, (int, np.integer)) else (int(v) for v in j)
            if l < k:
                raise ValueError(f"j must be (k, l) with k <= l, got {j!r}")
            keep &= (self.j >= k) & (self.j <= l)
        if not keep.any():
            raise ValueError(f"no samples with t in {t!r} and j in {j!r}")
        idx = np.nonzero(keep)[0]
        # a jump is kept when both its samples are (jump indices start at 1: k - 1 is its pre-jump sample)
        labels = [lab for k, lab in zip(self._jump_idx.tolist(), self.jump_labels) if keep[k] and keep[k - 1]]
        return HybridSolution(self.t[idx], self.j[idx], self.x[idx], self.termination, self.message, None,
                              self.state_names, jump_labels=labels, state_units=self.state_units,
                              time_unit=self.time_unit)

    def evaluate(self, fn):
        """``fn(x, t, j)`` (or ``fn(x)``, ``fn(x, t)``) at every sample, stacked: shape (N,) or (N, m).

        E.g. an output ``y = h(x)`` along the arc (HyEQ: ``HybridArc.evaluateFunction``).
        """
        from .sets import normalize_callable
        f = normalize_callable(fn, "fn")
        vals = [np.asarray(f(xk, float(tk), int(jk)), dtype=float) for xk, tk, jk in zip(self.x, self.t, self.j)]
        return np.stack(vals)

    def transform(self, fn, state_names=None, state_units=None):
        """A new solution on the same hybrid time domain with states ``fn(x, t, j)`` (HyEQ ``HybridArc.transform``)."""
        y = self.evaluate(fn)
        if y.ndim == 1:
            y = y.reshape(-1, 1)
        labels = self.jump_labels
        return HybridSolution(self.t, self.j, y, self.termination, self.message, None, state_names,
                              jump_labels=labels, state_units=state_units, time_unit=self.time_unit)

    def state(self, name):
        """The column of state ``name`` (needs state_names)."""
        if self.state_names is None:
            raise KeyError("solution has no state_names")
        try:
            return self.x[:, self.state_names.index(name)]
        except ValueError:
            raise KeyError(f"no state {name!r}; states are {', '.join(self.state_names)}") from None

    def __len__(self):
        return self.t.size

    def __repr__(self):
        return (f"<HybridSolution: {self.t.size} samples, t in [{self.t[0]:.6g}, {self.t[-1]:.6g}], "
                f"{self.jump_count} jumps, termination {self.termination}>")


def _cut_segments(t, j, x):
    """FlowSegments (samples only) of arrays on a hybrid time domain."""
    segs = []
    starts = np.r_[0, np.nonzero(np.diff(j) != 0)[0] + 1]
    ends = np.r_[starts[1:], t.size]
    for a, b in zip(starts, ends):
        ts, xs = t[a:b].copy(), x[a:b].copy()
        ts.setflags(write=False)
        xs.setflags(write=False)
        segs.append(FlowSegment(int(j[a]), ts, xs, None))
    return segs
