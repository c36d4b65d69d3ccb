"""Ensemble solves: many members of one hybrid system integrated in lockstep numpy arrays.

:func:`solve_ensemble` integrates N copies of a :class:`VectorizedSystem` (different
parameters ``p`` or initial states) at once. Every member has its own time, step size, error
control, event location, jumps and termination; what the members share is the work: one
flow-map call per Runge-Kutta stage for all members still flowing, one guard call per
sample for all of them, one jump-map call for all members jumping together. A member that
has ended costs nothing more. It is meant for campaigns (parameter sweeps, Monte Carlo runs,
capability envelopes) of a system whose maps are written with numpy on arrays of states.

The integrator
--------------
Each member is stepped by the explicit Runge-Kutta pair of Dormand and Prince (5th order
solution, 4th order error estimate, first same as last), with the continuous extension of
order 4 published with the DOPRI5 code:

* J. R. Dormand, P. J. Prince, "A family of embedded Runge-Kutta formulae",
  J. Comput. Appl. Math. 6 (1980) 19-26 (the tableau);
* L. F. Shampine, "Some practical Runge-Kutta formulas", Math. Comp. 46 (1986) 135-150, and
  E. Hairer, S. P. Norsett, G. Wanner, *Solving Ordinary Differential Equations I*, 2nd ed.,
  Springer 1993, Sec. II.4 (starting step size) and II.6 (dense output of DOPRI5).

The error norm is the root mean square of ``err / (atol + rtol max(|y|, |y_new|))`` over the
state components (the norm of scipy's ``RK45``, so tolerances mean the same as for
:func:`hybrid.solve`), a step is accepted when it is < 1, and the next step is
``h * clip(0.9 norm**(-1/5), 0.2, 10)`` (never growing right after a rejection), at most
``max_step``. The first step of a run is Hairer's estimate; after a jump the member carries
the step size it would have taken next (as :func:`hybrid.solve` does).

Semantics (what is the same as :func:`hybrid.solve`, and what is not)
---------------------------------------------------------------------
Same: membership ``guard <= set_tol``; jump priority in C ∩ D; a flow stops when the D guard
turns ``<= 0`` (enters D) or the C guard turns ``> 0`` (leaves C; then it jumps if in D within
``set_tol``, else ends NOT_IN_C_OR_D); each accepted step is sampled at ``event_scan`` interior
points of its dense output and its end; the crossing is located on the member's own dense
output by regula falsi to two ulps of t (for leaving C a point that has
left); the half-open restart after a jump; the Zeno rule on flow lengths (an accumulation after
>= 10 shrinking flows with a geometric trend, ``zeno_ratio``, ``zeno_jumps`` and the
repeating-state test for bursts, all relative to ``spacing(t)``, never to ``t_span``); the
terminations T_END, J_END, NOT_IN_C_OR_D, ZENO, NONFINITE, BLOWUP, STALL and STEP_LIMIT with
messages naming t, j and x.

Different:

* one method only (the Dormand-Prince pair above, the method of scipy's ``RK45`` but written
  here; its interpolant is the DOPRI5 one, not scipy's, so event times agree with
  :func:`hybrid.solve` to the integration tolerance, not bit for bit);
* priority ``"jump"`` only; no ``stop``, ``on_zeno``, absolute ``zeno_time`` or ``rng``;
* no grazing search: a crossing is seen when a sample of the guard has changed sign, so a
  tangential touch of D or a thin D crossed twice between two samples is missed (bound
  ``max_step``);
* the crossing is located by regula falsi with the Anderson-Bjorck scaling of the end that stays
  (N. Anderson, A. Bjorck, BIT 13 (1973) 253-264) and Dekker's rule that no trial point comes
  within the tolerance of an end (T. J. Dekker 1969, as in Brent's method), where
  :func:`hybrid.solve` uses the Illinois scaling: both stop within two ulps of t, so event
  times differ by at most a few ulps from that source;
* the half-open rule applies to the parts of D the jump guard returns (its columns, D being
  their union), not to the atoms of a :class:`hybrid.sets.Set`: right after a jump a member is
  in D when a part is ``< -set_tol``, or within ``set_tol`` of zero and moved there by the jump
  (by more than ``set_tol``); an intersection written with ``np.maximum`` is one part;
* one common ``t_span`` and ``j0`` for all members;
* dense output only on request (``dense_output=False`` by default, where :func:`hybrid.solve` has
  True), and empty jump labels.
"""

from __future__ import annotations

import numpy as np

from .solution import FlowSegment, HybridSolution, TerminationCause
# the constants of hybrid.solver's rules, with the same meaning (one definition)
from .solver import (_CARRY, _ESCAPE, _PAIR_SPAN, _STALL_RATIO, _STALL_STEPS, _ZENO_MIN_RUN, _ZERO_ULPS,
                     _check_span, _check_steps, _pair_rate_of)

__all__ = ["VectorizedSystem", "solve_ensemble"]

# ---- Dormand-Prince 5(4) (Dormand & Prince 1980), FSAL -------------------------------------------
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_A = (
    (),
    (1 / 5,),
    (3 / 40, 9 / 40),
    (44 / 45, -56 / 15, 32 / 9),
    (19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729),
    (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656),
    (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84),
)
#: 5th-order weights (= the last row of A: first same as last)
_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0.0])
#: 4th-order (embedded) weights
_BHAT = np.array([5179 / 57600, 0.0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40])
_E = _B - _BHAT
#: coefficients of the continuous extension of DOPRI5 (Hairer-Norsett-Wanner I, II.6)
_D = np.array([-12715105075 / 11282082432, 0.0, 87487479700 / 32700410799, -10690763975 / 1880347072,
               701980252875 / 199316789632, -1453857185 / 822651844, 69997945 / 29380423])

_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0
_EXPONENT = -1.0 / 5.0          # 1 / (order of the error estimate + 1)
_EPS = np.finfo(float).eps

_RING = 9                       # flow lengths kept per member for the geometric trend (the last 9)


class VectorizedSystem:
    """A hybrid system whose maps and guards act on a batch of members at once.

    Parameters
    ----------
    flow_map : callable
        ``F(X, t, j, p) -> (m, n)``: ``dx/dt`` of ``m`` members, with ``X`` of shape ``(m, n)``,
        ``t`` float array ``(m,)``, ``j`` int array ``(m,)`` and ``p`` the members' rows of the
        parameter array given to :func:`solve_ensemble` (or None). ``m`` is any subset of the
        ensemble (the members still flowing), so a map must work row by row.
    jump_map : callable
        ``G(X, t, j, p) -> (m, n)``: the states after a jump, called on the rows that jump.
    jump_guard : callable
        ``hD(X, t, j, p) -> (m,)``: D is ``{hD <= 0}`` (as :class:`hybrid.sets.Sublevel`);
        combine conditions with ``np.maximum`` (and) and ``np.minimum`` (or). Or ``(m, k)``:
        D is the union of the ``k`` parts ``{hD[:, i] <= 0}``, and the half-open rule after a
        jump applies to each part on its own (so ``D = {1} ∪ {2}`` works as in
        :func:`hybrid.solve`); the number of parts must not change.
    flow_guard : callable, optional
        ``hC(X, t, j, p) -> (m,)``: C is ``{hC <= 0}``; None means C is everywhere.
    state_names, state_units : sequence of str, optional
        One per state component; passed on to the solutions.
    time_unit : str, optional
    name : str, optional

    Examples
    --------
    The bouncing ball with one restitution per member (``p[:, 0]``):

    >>> import numpy as np, hybrid
    >>> balls = hybrid.VectorizedSystem(
    ...     flow_map=lambda X, t, j, p: np.stack([X[:, 1], np.full(len(X), -9.81)], axis=1),
    ...     jump_map=lambda X, t, j, p: np.stack([np.zeros(len(X)), -p[:, 0] * X[:, 1]], axis=1),
    ...     jump_guard=lambda X, t, j, p: np.maximum(X[:, 0], X[:, 1]),    # h <= 0 and v <= 0
    ...     flow_guard=lambda X, t, j, p: -X[:, 0])                        # h >= 0
    >>> sols = hybrid.solve_ensemble(balls, [[1.0, 0.0], [2.0, 0.0]], (0.0, 1.0), p=[[0.8], [0.5]])
    >>> [round(float(s.jump_times[0]), 6) for s in sols]     # sqrt(2 h0 / g)
    [0.451524, 0.638551]
    """

    def __init__(self, flow_map, jump_map, jump_guard, flow_guard=None, *, state_names=None, state_units=None,
                 time_unit=None, name=None):
        for what, fn in (("flow_map", flow_map), ("jump_map", jump_map), ("jump_guard", jump_guard)):
            if not callable(fn):
                raise TypeError(f"{what} must be a callable (X, t, j, p), got {type(fn).__name__}")
        if flow_guard is not None and not callable(flow_guard):
            raise TypeError(f"flow_guard must be None or a callable (X, t, j, p), got {type(flow_guard).__name__}")
        self.flow_map, self.jump_map = flow_map, jump_map
        self.jump_guard, self.flow_guard = jump_guard, flow_guard
        self.state_names = None if state_names is None else tuple(str(s) for s in state_names)
        if self.state_names is not None and len(set(self.state_names)) != len(self.state_names):
            raise ValueError(f"state_names must be unique, got {self.state_names}")
        self.state_units = None if state_units is None else tuple(str(u) for u in state_units)
        if self.state_units is not None and self.state_names is not None \
                and len(self.state_units) != len(self.state_names):
            raise ValueError(f"state_units has {len(self.state_units)} entries but there are "
                             f"{len(self.state_names)} state_names")
        self.time_unit = None if time_unit is None else str(time_unit)
        self.name = name or "VectorizedSystem"

    @property
    def dimension(self):
        """The state dimension if ``state_names`` or ``state_units`` fix it, else None."""
        if self.state_names is not None:
            return len(self.state_names)
        return None if self.state_units is None else len(self.state_units)

    def __repr__(self):
        return f"<{self.name}: dimension {self.dimension or '?'}, vectorised>"


def _note(exc, what, members, t):
    if hasattr(exc, "add_note"):
        ms = np.asarray(members).tolist()
        ts = np.asarray(t).tolist()
        more = f" (and {len(ms) - 5} more)" if len(ms) > 5 else ""
        exc.add_note(f"raised by {what} called on members {ms[:5]}{more} at t={ts[:5]} (hybrid.solve_ensemble)")
    return exc


def _call_map(fn, what, X, t, j, p, members):
    m, n = X.shape
    try:
        out = fn(X, t, j, p)
    except Exception as exc:  # noqa: BLE001 - the user's exception, with a note
        raise _note(exc, what, members, t)
    try:
        out = np.asarray(out, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{what} must return an array of shape ({m}, {n}) (one row per member); it returned "
                        f"{type(out).__name__} {out!r:.80}") from None
    if out.shape != (m, n):
        raise ValueError(f"{what} returned shape {out.shape} for {m} member(s) of dimension {n}; expected "
                         f"({m}, {n}) (one row per member)")
    return out


def _call_guard(fn, what, X, t, j, p, members, atoms=False):
    m = X.shape[0]
    try:
        out = fn(X, t, j, p)
    except Exception as exc:  # noqa: BLE001
        raise _note(exc, what, members, t)
    try:
        out = np.asarray(out, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{what} must return an array of shape {_guard_shapes(m, atoms)}; it returned "
                        f"{type(out).__name__} {out!r:.80}") from None
    if out.shape != (m,) and not (atoms and out.ndim == 2 and out.shape[0] == m and out.shape[1] >= 1):
        raise ValueError(f"{what} returned shape {out.shape} for {m} member(s); expected {_guard_shapes(m, atoms)}")
    return out


def _guard_shapes(m, atoms):
    """The shapes a guard may return, in words (for the error messages of :func:`_call_guard`)."""
    return f"({m},) (one value per member)" + (f" or ({m}, k) (k parts of a union)" if atoms else "")


def _rms(a):
    return np.sqrt(np.mean(a * a, axis=1))


def _check(system, x0, t_span, j_max, j0, p, rtol, atol, max_step, first_step, event_scan, set_tol, zeno_jumps,
           zeno_ratio, max_steps, dense_output):
    if not isinstance(system, VectorizedSystem):
        raise TypeError(f"system must be a hybrid.VectorizedSystem, got {type(system).__name__} (a scalar "
                        "hybrid.HybridSystem is solved by hybrid.solve)")
    try:
        X0 = np.array(x0, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"x0 must be an array of shape (N, n) of numbers (one row per member), got {x0!r:.80}") \
            from None
    if X0.ndim != 2 or X0.shape[0] < 1 or X0.shape[1] < 1:
        raise ValueError(f"x0 must have shape (N, n) with one row per member (N >= 1, n >= 1), got shape {X0.shape}")
    N, n = X0.shape
    if system.dimension is not None and n != system.dimension:
        raise ValueError(f"x0 has {n} columns but {system.name} has dimension {system.dimension}")
    if not np.all(np.isfinite(X0)):
        bad = int(np.nonzero(~np.all(np.isfinite(X0), axis=1))[0][0])
        raise ValueError(f"x0 must be finite; row {bad} is {X0[bad].tolist()}")
    if float(np.max(np.abs(X0))) > 1e150:
        raise ValueError("x0 has a component of magnitude > 1e150: its square overflows, so no error estimate "
                         "is meaningful; rescale the state")
    t0, tf = _check_span(t_span, j_max, j0)
    P = None
    if p is not None:
        try:
            P = np.asarray(p, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"p must be None or an array of numbers with one row per member, got {p!r:.80}") \
                from None
        if P.ndim == 0 or P.shape[0] != N:
            raise ValueError(f"p must have one row per member: shape ({N}, ...), got shape {P.shape}")
    a = _check_steps(n, t0, tf, rtol, atol, set_tol, max_step, first_step, event_scan, zeno_jumps, zeno_ratio,
                     max_steps)
    if not isinstance(dense_output, (bool, np.bool_)):
        raise TypeError(f"dense_output must be True or False, got {dense_output!r}")
    return X0, t0, tf, P, np.broadcast_to(a, (n,)).copy()


def solve_ensemble(system, x0, t_span, j_max=10**6, *, p=None, j0=0, rtol=1e-6, atol=1e-9, max_step=np.inf,
                   first_step=None, event_scan=4, set_tol=1e-9, zeno_jumps=50, zeno_ratio=1e-6, max_steps=10**6,
                   dense_output=False):
    """Solve N members of a vectorised hybrid system in lockstep; one :class:`HybridSolution` each.

    Parameters
    ----------
    system : VectorizedSystem
    x0 : array_like, shape (N, n)
        One initial state per member (finite).
    t_span : (float, float)
        ``(t0, t_end)``, common to all members, in the system's time unit; ``t_end`` may be
        ``inf`` if ``j_max`` is finite.
    j_max : int or inf
        Jumps per member (counted from ``j0``) after which it ends J_END.
    p : array_like, shape (N, ...), optional
        Per-member parameters; the maps get the rows of the members they are called on.
    j0 : int
        The jump counter of every ``x0``.
    rtol, atol : float, float or array (n,)
        Error tolerances of each member's steps (same norm as :func:`hybrid.solve` with RK45).
        ``rtol`` below ``100 eps`` is raised to that.
    max_step : float
        Largest step of any member.
    first_step : float, optional
        First step of every member; default: Hairer's starting-step estimate (one extra
        flow-map call).
    event_scan : int
        Interior samples of each step's dense output checked for a guard crossing (4).
    set_tol : float
        Membership tolerance of C and D (``guard <= set_tol``).
    zeno_jumps, zeno_ratio : int, float
        The Zeno rule of :func:`hybrid.solve`: a burst of instantaneous jumps ends ZENO when its
        state repeats after ``zeno_jumps`` of them (or at ``100 zeno_jumps``); an accumulation
        when the extrapolated time left is at most ``zeno_ratio`` of the contracting run.
    max_steps : int
        Accepted steps per member after which it ends STEP_LIMIT.
    dense_output : bool
        Keep each step's interpolant, so that every flow segment of a solution is continuous
        (``segment(t)``, ``solution.interpolate``, refined plots, the ``check_flow_map``
        oracle). Off by default: it keeps ``5 n + 2`` numbers per sample.

    Returns
    -------
    list of HybridSolution
        In the order of the rows of ``x0``; each with samples ``t``, ``j``, ``x`` (step ends,
        event points, post-jump states), ``termination``, ``message``, ``nfev`` (flow-map rows
        evaluated for that member), ``nsteps`` and, for ZENO, ``zeno_time``; with
        ``dense_output`` each segment's ``dense`` is the DOPRI5 interpolant of its steps
        (called like scipy's ``OdeSolution``), else None.

    Raises
    ------
    TypeError, ValueError
        A bad argument (named), or a map or guard returning the wrong shape (named, with the
        shape expected).
    """
    X0, t0, tf, P, atol = _check(system, x0, t_span, j_max, j0, p, rtol, atol, max_step, first_step, event_scan,
                                 set_tol, zeno_jumps, zeno_ratio, max_steps, dense_output)
    rtol = max(float(rtol), 100 * _EPS)
    return _Ensemble(system, X0, t0, tf, j_max, int(j0), P, rtol, atol, float(max_step), first_step,
                     int(event_scan), float(set_tol), int(zeno_jumps), float(zeno_ratio), int(max_steps),
                     bool(dense_output)).run()


class _Ensemble:
    def __init__(self, system, X0, t0, tf, j_max, j0, P, rtol, atol, max_step, first_step, event_scan, set_tol,
                 zeno_jumps, zeno_ratio, max_steps, keep_dense):
        self.sys = system
        self._k = None                          # parts of the jump guard (columns it returns)
        self.N, self.n = X0.shape
        N = self.N
        self.t0, self.tf, self.j_max, self.j0, self.P = t0, tf, j_max, j0, P
        self.rtol, self.atol, self.atol_max = rtol, atol, float(np.max(atol))
        self.max_step, self.first_step = max_step, first_step
        self.scan = np.arange(1, event_scan + 1) / (event_scan + 1)
        self.tol = set_tol
        self.zeno_jumps, self.zeno_ratio, self.max_steps = zeno_jumps, zeno_ratio, max_steps
        # per-member state
        self.X = X0.copy()
        self.t = np.full(N, t0)
        self.j = np.full(N, j0, dtype=np.int64)
        self.F0 = np.zeros_like(X0)             # f at (t, X): first stage of the next step
        self.h = np.full(N, np.nan)             # the step size to try next (nan: estimate it)
        self.rejected = np.zeros(N, dtype=bool)
        self.nfev = np.zeros(N, dtype=np.int64)
        self.nsteps = np.zeros(N, dtype=np.int64)
        self.flow_start = np.full(N, t0)
        self.scale = np.zeros(N)                # |x| scale of the flow's start (escape test)
        self.h_big = np.zeros(N)
        self.small = np.zeros(N, dtype=np.int64)
        self.last_L = np.zeros(N)               # longest flow so far (clamps a carried step)
        # Zeno bookkeeping (hybrid.solver._Run._zeno, vectorised)
        self.z_last = np.zeros(N)
        self.z_run = np.zeros(N, dtype=np.int64)
        self.z_start = np.zeros(N)
        self.z_ring = np.zeros((N, _RING))
        self.z_burst = np.zeros(N, dtype=np.int64)
        # the paired rule (flows shrinking in pairs, solver._Run._zeno): the last 2 _PAIR_SPAN + 1 flows
        self.z2_ring = np.zeros((N, 2 * _PAIR_SPAN + 1))
        self.z2_count = np.zeros(N, dtype=np.int64)
        self.z2_run = np.zeros(N, dtype=np.int64)
        self.z2_start = np.zeros(N)
        self.z_seen = {}
        # ends
        self.cause = [None] * N
        self.message = [""] * N
        self.zeno_time = [None] * N
        self.done = np.zeros(N, dtype=bool)
        # samples: chunks of (member, t, j, x) in time order per member, and with keep_dense the
        # interpolant of the step that ended at each sample (NaN for a flow's first sample)
        self.rec = []
        self.keep_dense = keep_dense
        self.rec_dense = []

    # -- helpers ------------------------------------------------------------------------
    def _p(self, rows):
        return None if self.P is None else self.P[rows]

    def _f(self, X, t, j, rows):
        self.nfev[rows] += 1
        return _call_map(self.sys.flow_map, "flow_map", X, t, j, self._p(rows), rows)

    def _hd(self, X, t, j, rows):
        """D's guard: the jump guard, or the smallest of its parts (D is their union)."""
        return _union(self._hd_parts(X, t, j, rows))

    def _hd_parts(self, X, t, j, rows):
        g = _call_guard(self.sys.jump_guard, "jump_guard", X, t, j, self._p(rows), rows, atoms=True)
        if g.ndim == 1:
            g = g[:, None]
        if self._k is None:
            self._k = g.shape[1]
        elif g.shape[1] != self._k:
            raise ValueError(f"jump_guard returned {g.shape[1]} parts for {g.shape[0]} member(s); it returned "
                             f"{self._k} before (the number of parts must not change during a run)")
        return g

    def _hc(self, X, t, j, rows):
        if self.sys.flow_guard is None:
            return np.full(X.shape[0], -np.inf)
        return _call_guard(self.sys.flow_guard, "flow_guard", X, t, j, self._p(rows), rows)

    def _record(self, rows, t, j, X, coef=None):
        if rows.size:
            self.rec.append((rows, np.array(t, dtype=float), np.array(j, dtype=np.int64), np.array(X, dtype=float)))
            if self.keep_dense:
                self.rec_dense.append(np.full((rows.size, 2 + 5 * self.n), np.nan) if coef is None else coef)

    def _end(self, rows, cause, messages, zeno_times=None):
        for k, m in enumerate(rows.tolist()):
            self.cause[m] = cause
            self.message[m] = messages[k] if not isinstance(messages, str) else messages
            if zeno_times is not None:
                self.zeno_time[m] = float(zeno_times[k])
        self.done[rows] = True

    def _escaping(self, rows, Y):
        finite = np.all(np.isfinite(Y), axis=1)
        with np.errstate(invalid="ignore", over="ignore"):
            big = np.max(np.abs(np.where(np.isfinite(Y), Y, 0.0)), axis=1)
        return (~finite) | (big >= _ESCAPE * self.scale[rows])

    # -- the run --------------------------------------------------------------------------
    def run(self):
        N = self.N
        rows = np.arange(N)
        self._record(rows, self.t, self.j, self.X)
        gc = self._hc(self.X, self.t, self.j, rows)
        parts = self._hd_parts(self.X, self.t, self.j, rows)
        gd = _union(parts)
        bad = np.isnan(gc) | np.isnan(gd)
        if bad.any():
            raise ValueError(f"a guard returned NaN at x0 (member {int(np.nonzero(bad)[0][0])}); guards must be "
                             "real numbers")
        self._decide(rows, gc, gd, gd <= self.tol, parts)
        while True:
            act = np.nonzero(~self.done)[0]
            if act.size == 0:
                break
            self._step(act)
        return self._solutions()

    def _decide(self, rows, gc, gd, in_d, parts):
        """At a decision point (start, or after a jump): jump, start a flow, or end.

        ``gc``, ``gd``: the guards at the rows' states; ``parts``: the jump guard's parts there
        (what :meth:`_jump` compares the parts after a jump with).
        """
        tol = self.tol
        while rows.size:
            in_c = gc <= tol
            jump = in_d
            stuck = ~in_d & ~in_c
            if stuck.any():
                s = rows[stuck]
                self._end(s, TerminationCause.NOT_IN_C_OR_D,
                          [f"the state is in neither C nor D at t={self.t[m]:.17g}, j={self.j[m]}: "
                           f"x={self.X[m].tolist()} (C guard {gc[stuck][k]:.3g}, D guard {gd[stuck][k]:.3g}, "
                           f"set_tol {tol:g})" for k, m in enumerate(s.tolist())])
            self._start_flows(rows[~in_d & in_c])
            rows = rows[jump]
            if not rows.size:
                return
            rows, gc, gd, in_d, parts = self._jump(rows, parts[jump])

    def _start_flows(self, rows):
        if not rows.size:
            return
        ended = self.t[rows] >= self.tf
        if ended.any():
            self._end(rows[ended], TerminationCause.T_END, f"reached t_end={self.tf:g}")
            rows = rows[~ended]
            if not rows.size:
                return
        X, t, j = self.X[rows], self.t[rows], self.j[rows]
        F0 = self._f(X, t, j, rows)
        self.F0[rows] = F0
        self.flow_start[rows] = t
        self.scale[rows] = np.maximum(np.max(np.abs(X), axis=1), self.atol_max / self.rtol)
        self.h_big[rows] = 0.0
        self.small[rows] = 0
        self.rejected[rows] = False
        bad = ~np.all(np.isfinite(F0), axis=1)
        if bad.any():
            b = rows[bad]
            self._end(b, TerminationCause.NONFINITE,
                      [f"the flow map returned {self.F0[m].tolist()} at t={self.t[m]:.17g}, j={self.j[m]}, "
                       f"x={self.X[m].tolist()}" for m in b.tolist()])
            rows, X, t, F0 = rows[~bad], X[~bad], t[~bad], F0[~bad]
            j = j[~bad]
            if not rows.size:
                return
        room = self.tf - t
        h = self.h[rows].copy()
        fresh = np.isnan(h)
        if self.first_step is not None:
            h[fresh] = self.first_step
        elif fresh.any():
            h[fresh] = self._initial_step(rows[fresh], X[fresh], t[fresh], j[fresh], F0[fresh])
        carried = ~fresh & (self.last_L[rows] > 0)
        h[carried] = np.minimum(h[carried], _CARRY * self.last_L[rows][carried])
        self.h[rows] = np.minimum(np.minimum(h, room), self.max_step)

    def _initial_step(self, rows, X, t, j, F0):
        """Starting step (Hairer, Norsett & Wanner I, Sec. II.4), one flow-map call for all rows."""
        sc = self.atol + np.abs(X) * self.rtol
        d0, d1 = _rms(X / sc), _rms(F0 / sc)
        h0 = np.where((d0 < 1e-5) | (d1 < 1e-5), 1e-6, 0.01 * d0 / np.where(d1 > 0, d1, 1.0))
        h0 = np.minimum(h0, np.maximum(self.tf - t, 0.0))
        h0 = np.where(h0 > 0, h0, 1e-6)
        with np.errstate(invalid="ignore", over="ignore"):
            F1 = self._f(X + h0[:, None] * F0, t + h0, j, rows)
            d2 = _rms((F1 - F0) / sc) / h0
            dm = np.maximum(d1, d2)
            h1 = np.where(dm <= 1e-15, np.maximum(1e-6, h0 * 1e-3), (0.01 / np.where(dm > 0, dm, 1.0)) ** 0.2)
        h = np.minimum(100 * h0, h1)
        return np.where(np.isfinite(h) & (h > 0), h, h0)

    # -- one step of every active member ------------------------------------------------------
    def _step(self, rows):
        # step limit
        lim = self.nsteps[rows] >= self.max_steps
        if lim.any():
            r = rows[lim]
            self._end(r, TerminationCause.STEP_LIMIT,
                      [f"max_steps={self.max_steps} ODE steps taken at t={self.t[m]:.17g}, j={self.j[m]}, "
                       f"x={self.X[m].tolist()}" for m in r.tolist()])
            rows = rows[~lim]
            if not rows.size:
                return
        t, X, j = self.t[rows], self.X[rows], self.j[rows]
        h_abs = np.minimum(self.h[rows], self.max_step)
        min_step = 10 * np.spacing(np.abs(t))
        # a step below 10 spacings of t fails only after a rejection (the error control asked for
        # it); otherwise it is raised to that (e.g. the last sliver of room before t_end)
        tiny = (h_abs < min_step) & self.rejected[rows]
        h_abs = np.maximum(h_abs, min_step)
        if tiny.any():
            r = rows[tiny]
            esc = self._escaping(r, self.X[r])
            for flag, cause in ((esc, TerminationCause.BLOWUP), (~esc, TerminationCause.STALL)):
                if flag.any():
                    rr = r[flag]
                    self._end(rr, cause, [
                        (f"finite-time escape: the state grew to {self.X[m].tolist()} at t={self.t[m]:.17g}, "
                         f"j={self.j[m]} (the step size collapsed)") if cause is TerminationCause.BLOWUP else
                        (f"the step size collapsed at t={self.t[m]:.17g}, j={self.j[m]}, x={self.X[m].tolist()} "
                         f"(step {self.h[m]:.3g} below 10 spacings of t)") for m in rr.tolist()])
            keep = ~tiny
            rows, t, X, j, h_abs = rows[keep], t[keep], X[keep], j[keep], h_abs[keep]
            if not rows.size:
                return
        with np.errstate(over="ignore"):
            t_new = t + h_abs
        over = ~np.isfinite(t_new)
        if over.any():
            # t_span=(t0, inf) and nothing ended the member: its step grew until time overflowed
            r = rows[over]
            self._end(r, TerminationCause.NONFINITE,
                      [f"time overflowed the float range (t_span ends at inf and nothing ended the run first: "
                       f"give j_max or max_steps) after t={self.t[m]:.17g}, j={self.j[m]}, x={self.X[m].tolist()}"
                       for m in r.tolist()])
            keep = ~over
            rows, t, X, j, h_abs, t_new = rows[keep], t[keep], X[keep], j[keep], h_abs[keep], t_new[keep]
            if not rows.size:
                return
        t_new = np.where(t_new > self.tf, self.tf, t_new)
        h = t_new - t
        hc = h[:, None]
        K = np.empty((7,) + X.shape)          # the stages, K[0] = f(t, X) carried from the last step
        K[0] = self.F0[rows]
        # Sums over stages are accumulated element by element in a fixed order (no matrix
        # product: BLAS may sum in an order that depends on the number of rows), so that a
        # member's result does not depend on the other members, to the last bit.
        with np.errstate(invalid="ignore", over="ignore"):
            for s in range(1, 7):
                Y = X + hc * _combine(_A[s], K)
                K[s] = self._f(Y, t + _C[s] * h, j, rows)
            Y_new = Y                         # the last row of A is the 5th-order weights (FSAL)
            err = hc * _combine(_E, K)
            sc = self.atol + self.rtol * np.maximum(np.abs(X), np.abs(Y_new))
            norm = _rms(err / sc)
        stage_bad = ~np.all(np.isfinite(K[1:]), axis=(0, 2))
        if stage_bad.any():
            r = rows[stage_bad]
            esc = self._escaping(r, self.X[r])
            msgs = []
            for k, m in enumerate(r.tolist()):
                if esc[k] and np.all(np.isfinite(self.X[m])):
                    msgs.append(f"finite-time escape: the state grew to {self.X[m].tolist()} at t={self.t[m]:.17g}, "
                                f"j={self.j[m]} (the flow map returned a non-finite value in the next step)")
                else:
                    msgs.append(f"the flow map returned a non-finite value within the step from t={self.t[m]:.17g} "
                                f"(h={h[stage_bad][k]:.3g}) at j={self.j[m]}, x={self.X[m].tolist()}")
            for flag, cause in ((esc, TerminationCause.BLOWUP), (~esc, TerminationCause.NONFINITE)):
                if flag.any():
                    self._end(r[flag], cause, [msg for msg, fl in zip(msgs, flag) if fl])
            ok = ~stage_bad
            rows, t, X, j, h, t_new, Y_new, norm = (rows[ok], t[ok], X[ok], j[ok], h[ok], t_new[ok], Y_new[ok],
                                                    norm[ok])
            K = K[:, ok]
            if not rows.size:
                return
        acc = norm < 1.0
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            fac = _SAFETY * norm ** _EXPONENT
        # rejected: shrink
        rej = ~acc
        if rej.any():
            r = rows[rej]
            self.h[r] = h[rej] * np.maximum(_MIN_FACTOR, np.where(np.isfinite(fac[rej]), fac[rej], _MIN_FACTOR))
            self.rejected[r] = True
        if not acc.any():
            return
        fa = np.where(norm[acc] == 0, _MAX_FACTOR, np.minimum(_MAX_FACTOR, fac[acc]))
        ra = rows[acc]
        fa = np.where(self.rejected[ra], np.minimum(1.0, fa), fa)
        self.rejected[ra] = False
        ha = h[acc]
        with np.errstate(over="ignore"):          # t_span=(t0, inf): caught as a time overflow above
            self.h[ra] = ha * fa
        self.nsteps[ra] += 1
        X, t, j, t_new, Y_new = X[acc], t[acc], j[acc], t_new[acc], Y_new[acc]
        K = K[:, acc]
        # stall: many consecutive steps far below the flow's largest
        self.h_big[ra] = np.maximum(self.h_big[ra], ha)
        sm = ha < _STALL_RATIO * self.h_big[ra]
        self.small[ra] = np.where(sm, self.small[ra] + 1, 0)
        # dense output of the step (DOPRI5's continuous extension)
        hcol = ha[:, None]
        r2 = Y_new - X
        r3 = hcol * K[0] - r2
        r4 = r2 - hcol * K[6] - r3
        r5 = hcol * _combine(_D, K)
        dense = _Dense(t, ha, X, r2, r3, r4, r5)
        self._events(ra, t, j, t_new, Y_new, K[6], dense)

    def _events(self, rows, t_old, j, t_new, Y_new, F_new, dense):
        """Sample the guards on the accepted steps, locate the first crossing, stop there."""
        m = rows.size
        S = self.scan.size
        tol = self.tol
        if S:
            ts = t_old[None, :] + (t_new - t_old)[None, :] * self.scan[:, None]      # (S, m)
            ts = np.concatenate([ts, t_new[None, :]], axis=0)
            Xs = np.concatenate([dense.at(np.arange(m), ts[:-1].reshape(-1), rep=S), Y_new], axis=0)
        else:
            ts = t_new[None, :]
            Xs = Y_new
        big_rows = np.tile(rows, S + 1)
        tt, jj = ts.reshape(-1), np.tile(j, S + 1)
        vd = self._hd(Xs, tt, jj, big_rows).reshape(S + 1, m)
        vc = self._hc(Xs, tt, jj, big_rows).reshape(S + 1, m)
        nan = np.isnan(vd).any(axis=0) | np.isnan(vc).any(axis=0)
        d_cr = vd <= 0.0
        c_cr = vc > 0.0
        cross = d_cr | c_cr
        hit = cross.any(axis=0) & ~nan
        # non-finite state or NaN guard: end at the step start
        bad_state = ~np.all(np.isfinite(Y_new), axis=1)
        fail = nan | bad_state
        if fail.any():
            r = rows[fail]
            self._end(r, TerminationCause.NONFINITE,
                      [(f"the ODE step returned a non-finite state" if bad_state[fail][k] else
                        "a guard returned NaN") + f" after t={self.t[mm]:.17g}, j={self.j[mm]}, "
                       f"x={self.X[mm].tolist()}" for k, mm in enumerate(r.tolist())])
        hit &= ~fail
        plain = ~hit & ~fail
        # members without an event: advance to the step end
        if plain.any():
            rp = rows[plain]
            self.t[rp], self.X[rp], self.F0[rp] = t_new[plain], Y_new[plain], F_new[plain]
            self._record(rp, t_new[plain], j[plain], Y_new[plain],
                         dense.coef(np.nonzero(plain)[0]) if self.keep_dense else None)
            stall = self.small[rp] >= _STALL_STEPS
            if stall.any():
                rs = rp[stall]
                self._end(rs, TerminationCause.STALL,
                          [f"the step size collapsed at t={self.t[q]:.17g}, j={self.j[q]}, x={self.X[q].tolist()}: "
                           f"{self.small[q]} consecutive steps below {_STALL_RATIO:g} of the flow's largest step "
                           f"{self.h_big[q]:.3g}" for q in rs.tolist()])
            tend = (t_new[plain] >= self.tf) & ~stall
            if tend.any():
                self._end(rp[tend], TerminationCause.T_END, f"reached t_end={self.tf:g}")
        if not hit.any():
            return
        # members with an event: the first sample that crossed brackets it
        hi = np.nonzero(hit)[0]
        k = np.argmax(cross[:, hi], axis=0)
        tb = ts[k, hi]
        ta = np.where(k > 0, ts[np.maximum(k - 1, 0), hi], t_old[hi])
        dcr = d_cr[k, hi]
        ccr = c_cr[k, hi]
        sub = dense.take(hi)
        jh, rh = j[hi], rows[hi]
        te = tb.copy()
        leave = np.zeros(hi.size, dtype=bool)
        nan_met = np.zeros(hi.size, dtype=bool)    # a guard was NaN where its event was located
        # the guards the scan holds at the bracket's ends (NaN: not held): at its interior points,
        # where it evaluated them at the very states the interpolant gives there, not at the step's
        # start and end (X and Y_new, which the interpolant reproduces only to rounding)
        def held(v, q):
            kq, cq = k[q], hi[q]
            return np.where(kq > 0, v[kq - 1, cq], np.nan), np.where(kq < S, v[kq, cq], np.nan)

        if dcr.any():
            q = np.nonzero(dcr)[0]
            ga_d, gb_d = held(vd, q)
            te[q] = self._locate(self._hd, sub.take(q), rh[q], jh[q], ta[q], tb[q], rising=False, ga=ga_d,
                                 gb=gb_d)
            nan_met[q] = np.isnan(te[q])
        if ccr.any():
            q = np.nonzero(ccr)[0]
            need = np.ones(q.size, dtype=bool)
            both = dcr[q]
            vce = None
            if both.any():
                qb = q[both]
                vce = self._hc(sub.take(qb).at_t(te[qb]), te[qb], jh[qb], rh[qb])
                nan_met[qb] |= np.isnan(vce)
                need[both] = vce > tol
            if need.any():
                ga_c, gb_c = held(vc, q)
                if vce is not None:
                    gb_c[both] = vce             # the C guard at the end of its bracket, te
                q = q[need]
                tc = self._locate(self._hc, sub.take(q), rh[q], jh[q], ta[q], te[q], rising=True, ga=ga_c[need],
                                  gb=gb_c[need])
                nan_met[q] |= np.isnan(tc)
                first = (tc < te[q]) | ~dcr[q]
                te[q[first]] = tc[first]
                leave[q[first]] = True
        if nan_met.any():
            # end at the step start, as a NaN guard at a scan sample does
            r = rh[nan_met]
            self._end(r, TerminationCause.NONFINITE,
                      [f"a guard returned NaN where its event was located, after t={self.t[mm]:.17g}, "
                       f"j={self.j[mm]}, x={self.X[mm].tolist()}" for mm in r.tolist()])
            keep = np.nonzero(~nan_met)[0]
            if not keep.size:
                return
            hi, te, leave, jh, rh, sub = hi[keep], te[keep], leave[keep], jh[keep], rh[keep], sub.take(keep)
        xe = sub.at_t(te)
        # record the event point (unless it is the step's start, already recorded)
        new = te != t_old[hi]
        self._record(rh[new], te[new], jh[new], xe[new], sub.coef(np.nonzero(new)[0]) if self.keep_dense else None)
        self.t[rh], self.X[rh] = te, xe
        L = te - self.flow_start[rh]
        self.last_L[rh] = np.maximum(self.last_L[rh], L)
        parts = self._hd_parts(xe, te, jh, rh)
        gd = _union(parts)
        in_d = ~leave | (gd <= tol)
        out = leave & ~in_d
        if out.any():
            ro = rh[out]
            self._end(ro, TerminationCause.NOT_IN_C_OR_D,
                      [f"the flow {'leaves C at once' if self.flow_start[q] == self.t[q] else 'left C'} at "
                       f"t={self.t[q]:.17g}, j={self.j[q]}, outside D: x={self.X[q].tolist()}" for q in ro.tolist()])
        rj = rh[in_d]
        if rj.size:
            self._decide(rj, np.zeros(rj.size), np.full(rj.size, -np.inf), np.ones(rj.size, dtype=bool),
                         parts[in_d])

    def _locate(self, guard, dense, rows, j, ta, tb, rising, ga, gb):
        """Times in (ta, tb] where ``guard`` along each row's dense output crosses 0 (regula falsi, vectorised).

        ``rising``: from <= 0 to > 0 (leaving C; the point returned has crossed), otherwise from
        > 0 to <= 0 (entering D; the point nearest the root). As ``hybrid.solver._Run._locate``,
        ``ga`` and ``gb`` are the guard at ``ta`` and ``tb`` where the caller holds it (NaN where
        not): held at the states this dense output gives there, so the rows that have them are not
        evaluated again. Held values come from the scan's larger batch: a guard whose value for a row
        depends on the batch it is evaluated in (numpy's vectorised ``exp``/``sin`` may differ in the
        last bit with the array's alignment on some CPUs, ``docs/hybrid.md``) may then give other
        last bits than evaluating them here would, not less correct ones.
        """
        m = rows.size
        nan_met = np.zeros(m, dtype=bool)     # rows whose guard was NaN at a point of the search

        def seen(v, idx):
            """``v``, the guard at rows ``idx``; a NaN among them marks its row."""
            bad = np.isnan(v)
            if bad.any():
                nan_met[idx[bad]] = True
            return v

        def g(idx, s):
            return seen(guard(dense.take(idx).at_t(s), s, j[idx], rows[idx]), idx)

        def fill(v, idx, s):
            """Evaluate the guard into ``v`` where it is NaN (``v``: rows ``idx`` at times ``s``)."""
            miss = np.isnan(v)
            if miss.any():
                v[miss] = g(idx[miss], s[miss])

        all_idx = np.arange(m)
        ta, tb, ga, gb = ta.copy(), tb.copy(), ga.copy(), gb.copy()
        fill(ga, all_idx, ta)
        out = np.full(m, np.nan)
        wrong = (ga >= 0.0) if rising else (ga <= 0.0)
        if wrong.any():
            # only at a flow's start on the boundary: does it cross at once, or move inside first?
            w = np.nonzero(wrong)[0]
            hi, g_hi = tb[w].copy(), gb[w].copy()          # the probe's upper end and the guard there
            found = np.zeros(w.size, dtype=bool)
            for _ in range(64):
                open_ = ~found
                if not open_.any():
                    break
                wi = w[open_]
                tn = ta[wi] + (hi[open_] - ta[wi]) * 0.5
                moved = tn > ta[wi]
                gn = g(wi, tn)
                inside = ((gn <= 0.0) if rising else (gn > 0.0)) & moved
                oi = np.nonzero(open_)[0]
                fi = oi[inside]
                tb[w[fi]] = hi[fi]
                gb[w[fi]] = g_hi[fi]
                ta[w[fi]] = tn[inside]
                ga[w[fi]] = gn[inside]
                found[fi] = True
                hi[oi[~inside]] = tn[~inside]
                g_hi[oi[~inside]] = gn[~inside]
                stuck = oi[~moved]
                if stuck.size:
                    found[stuck] = True          # no room left: it crosses at once
                    out[w[stuck]] = ta[w[stuck]]
            at_once = w[~found]
            out[at_once] = ta[at_once]
            # rows that stopped at once (no room) keep out; the others (inside found) are bracketed
        todo = np.isnan(out)
        if todo.any():
            q = np.nonzero(todo)[0]
            gb = gb[q]
            fill(gb, q, tb[q])
            exact = gb == 0.0
            out[q[exact]] = tb[q[exact]]
            q, gb = q[~exact], gb[~exact]
            if q.size:
                dq, jq, rq = dense.take(q), j[q], rows[q]

                out[q] = _illinois(lambda s: seen(guard(dq.at_t(s), s, jq, rq), q), ta[q], tb[q], ga[q], gb,
                                   crossed=rising, tol=self.tol)
        out[nan_met] = np.nan
        return out

    def _pair_rate(self, mm):
        """solver._Run._pair_rate for member ``mm``: the per-pair rate of its last 2 _PAIR_SPAN + 1
        flows of a length if they shrink at one geometric rate, else None."""
        R2 = 2 * _PAIR_SPAN + 1
        cnt = int(self.z2_count[mm])
        if cnt < R2:
            return None
        ring = self.z2_ring[mm]
        return _pair_rate_of(float(ring[cnt % R2]), float(ring[(cnt - 1 - _PAIR_SPAN) % R2]),
                             float(ring[(cnt - 1) % R2]))

    # -- jumps ----------------------------------------------------------------------------
    def _jump(self, rows, gd_before):
        """Jump the given members (``gd_before``: the jump guard's parts at their states); return
        the rows that go on to a decision, with their guards and parts after the jump."""
        tol = self.tol
        jmax = (self.j[rows] - self.j0) >= self.j_max
        if jmax.any():
            r = rows[jmax]
            self._end(r, TerminationCause.J_END, [f"reached j_max={self.j_max} (j={self.j[q]})" for q in r.tolist()])
            rows, gd_before = rows[~jmax], gd_before[~jmax]
        if not rows.size:
            return rows, None, None, None, None
        X, t, j = self.X[rows], self.t[rows], self.j[rows]
        Xp = _call_map(self.sys.jump_map, "jump_map", X, t, j, self._p(rows), rows)
        L = t - self.flow_start[rows]
        jn = j + 1
        self.j[rows] = jn
        self.X[rows] = Xp
        self.flow_start[rows] = t
        self._record(rows, t, jn, Xp)
        fin = np.all(np.isfinite(Xp), axis=1)
        if not fin.all():
            r = rows[~fin]
            self._end(r, TerminationCause.NONFINITE,
                      [f"the jump map returned a non-finite state at t={self.t[q]:.17g}, j={self.j[q] - 1}: "
                       f"{self.X[q].tolist()} (from x={X[~fin][k].tolist()})" for k, q in enumerate(r.tolist())])
        jend = fin & ((jn - self.j0) >= self.j_max)
        if jend.any():
            r = rows[jend]
            self._end(r, TerminationCause.J_END, [f"reached j_max={self.j_max} (j={self.j[q]})" for q in r.tolist()])
        go = fin & ~jend
        zeno = np.zeros(rows.size, dtype=bool)
        if go.any():
            zeno[go] = self._zeno(rows[go], L[go], t[go], Xp[go])
        go &= ~zeno
        rows, Xp, t, jn, gd_before = rows[go], Xp[go], t[go], jn[go], gd_before[go]
        if not rows.size:
            return rows, None, None, None, None
        gc = self._hc(Xp, t, jn, rows)
        parts = self._hd_parts(Xp, t, jn, rows)
        # half-open, part by part: a part satisfied by more than set_tol, or moved onto its
        # boundary by the jump; one that sat on its boundary before and after does not count
        sat = (parts < -tol) | ((parts <= tol) & (np.abs(parts - gd_before) > tol))
        in_d = np.any(sat, axis=1)
        return rows, gc, _union(parts), in_d, parts

    def _zeno(self, rows, L, t, X):
        """hybrid.solver._Run._zeno for many members: returns the mask of those that end ZENO."""
        eps0 = _ZERO_ULPS * np.spacing(np.abs(t))
        zero = L <= eps0
        run = self.z_run[rows]
        cont = (run > 0) & (zero | (L < self.z_last[rows] - eps0))   # shrinking flows (solver._zeno)
        run = np.where(cont, run + 1, 1)
        self.z_run[rows] = run
        self.z_start[rows] = np.where(cont, self.z_start[rows], t - L)
        self.z_ring[rows, (run - 1) % _RING] = L
        self.z_last[rows] = L
        R2 = 2 * _PAIR_SPAN + 1
        cnt = self.z2_count[rows]
        two_back = self.z2_ring[rows, (cnt - 2) % R2]
        cont2 = (cnt >= 2) & (zero | (L < two_back - eps0))
        run2 = np.where(cont2, self.z2_run[rows] + 1, 1)
        self.z2_run[rows] = run2
        self.z2_start[rows] = np.where(cont2, self.z2_start[rows], t - L)
        # the trend is read on flows of a length (a burst adds none), as in solver._Run._zeno
        rz = rows[~zero]
        self.z2_ring[rz, cnt[~zero] % R2] = L[~zero]
        cnt = np.where(zero, cnt, cnt + 1)             # the count of flows of a length, now
        self.z2_count[rows] = cnt
        out = np.zeros(rows.size, dtype=bool)
        t_star = t.copy()
        msgs = [""] * rows.size
        if zero.any():
            for k in np.nonzero(zero)[0].tolist():
                mm = int(rows[k])
                self.z_burst[mm] += 1
                burst = int(self.z_burst[mm])
                seen = self.z_seen.setdefault(mm, set())
                key = X[k].tobytes()
                if int(run[k]) - burst >= _ZENO_MIN_RUN:
                    out[k] = True
                    msgs[k] = (f"accumulation of jumps: {int(run[k])} shrinking flows reached numerically zero "
                               "length at t")
                elif int(run2[k]) - burst >= 2 * _ZENO_MIN_RUN and self._pair_rate(mm) is not None:
                    out[k] = True
                    msgs[k] = (f"accumulation of jumps: {int(run2[k]) - burst} flows contracting in pairs reached "
                               "numerically zero length at t")
                elif burst >= self.zeno_jumps and key in seen:
                    out[k] = True
                    msgs[k] = f"chattering: a burst of {burst} instantaneous jumps with a repeating state"
                elif burst >= 100 * self.zeno_jumps:
                    out[k] = True
                    msgs[k] = f"a burst of {burst} instantaneous jumps did not end"
                else:
                    seen.add(key)
        nz = ~zero
        if nz.any():
            r = rows[nz]
            self.z_burst[r] = 0
            for mm in r.tolist():
                self.z_seen.pop(mm, None)
            cand = nz & (run >= _ZENO_MIN_RUN)
            if cand.any():
                q = np.nonzero(cand)[0]
                first = self.z_ring[rows[q], run[q] % _RING]
                with np.errstate(divide="ignore", invalid="ignore"):
                    ratio = np.where(first > 0, (L[q] / np.where(first > 0, first, 1.0)) ** (1.0 / 8.0), np.inf)
                    rest = L[q] * ratio / (1.0 - ratio)
                z = (first > 0) & (ratio <= 0.999) & (rest <= self.zeno_ratio * (t[q] - self.z_start[rows[q]]))
                for k in np.nonzero(z)[0].tolist():
                    i = int(q[k])
                    out[i] = True
                    t_star[i] = t[i] + rest[k]
                    msgs[i] = (f"accumulation of jumps: {int(run[i])} contracting flows (ratio {ratio[k]:.4g}), "
                               f"{rest[k]:.3g} left to the Zeno time")
            cand2 = nz & ~out & (run2 >= 2 * _ZENO_MIN_RUN) & (cnt >= R2)
            for i in np.nonzero(cand2)[0].tolist():
                mm = int(rows[i])
                rho = self._pair_rate(mm)
                if rho is None:
                    continue
                rest = (L[i] + self.z2_ring[mm, (cnt[i] - 2) % R2]) * rho / (1.0 - rho)
                if rest <= self.zeno_ratio * (t[i] - self.z2_start[mm]):
                    out[i] = True
                    t_star[i] = t[i] + rest
                    msgs[i] = (f"accumulation of jumps: {int(run2[i])} flows contracting in pairs (ratio "
                               f"{rho:.4g} a pair), {rest:.3g} left to the Zeno time")
        if out.any():
            r = rows[out]
            self._end(r, TerminationCause.ZENO,
                      [f"Zeno: {msgs[k]}; estimated Zeno time {t_star[k]:.17g}; stopped at t={t[k]:.17g}, "
                       f"j={self.j[rows[k]]}, x={X[k].tolist()}" for k in np.nonzero(out)[0].tolist()],
                      zeno_times=t_star[out])
        return out

    # -- output -----------------------------------------------------------------------------
    def _solutions(self):
        M = np.concatenate([c[0] for c in self.rec])
        T = np.concatenate([c[1] for c in self.rec])
        J = np.concatenate([c[2] for c in self.rec])
        X = np.concatenate([c[3] for c in self.rec], axis=0)
        order = np.argsort(M, kind="stable")
        counts = np.bincount(M, minlength=self.N)
        bounds = np.r_[0, np.cumsum(counts)]
        T, J, X = T[order], J[order], X[order]
        C = np.concatenate(self.rec_dense, axis=0)[order] if self.keep_dense else None
        s = self.sys
        sols = []
        for m in range(self.N):
            a, b = bounds[m], bounds[m + 1]
            t, jj, x = T[a:b].copy(), J[a:b].copy(), X[a:b].copy()
            for arr in (t, jj, x):
                arr.setflags(write=False)
            # the flow segments as read-only views of the member's arrays (no copy per segment)
            cuts = np.r_[0, np.flatnonzero(np.diff(jj)) + 1, t.size].tolist()
            jl = jj.tolist()
            if C is None:
                segs = [FlowSegment(jl[c0], t[c0:c1], x[c0:c1], None) for c0, c1 in zip(cuts[:-1], cuts[1:])]
            else:
                Cm = C[a:b]
                segs = [FlowSegment(jl[c0], t[c0:c1], x[c0:c1],
                                    _SegmentDense(t[c0:c1], Cm[c0 + 1:c1], self.n) if c1 - c0 > 1 else None)
                        for c0, c1 in zip(cuts[:-1], cuts[1:])]
            sols.append(HybridSolution(t, jj, x, self.cause[m], self.message[m], segs, s.state_names,
                                       int(self.nfev[m]), int(self.nsteps[m]), state_units=s.state_units,
                                       time_unit=s.time_unit, zeno_time=self.zeno_time[m]))
        return sols


class _SegmentDense:
    """A flow segment's continuous extension: the DOPRI5 interpolant of each of its steps.

    Called like scipy's ``OdeSolution``: ``dense(t)`` is ``(n,)`` for a scalar ``t`` and
    ``(n, len(t))`` for an array.
    """

    __slots__ = ("ts", "c", "n")

    def __init__(self, ts, c, n):
        self.ts, self.c, self.n = ts, c, n

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        tt = np.atleast_1d(t).ravel()
        k = np.clip(np.searchsorted(self.ts, tt, side="right") - 1, 0, len(self.c) - 1)
        c, n = self.c[k], self.n
        y = _Dense(c[:, 0], c[:, 1], *(c[:, 2 + i * n:2 + (i + 1) * n] for i in range(5))).at_t(tt)
        return y[0] if t.ndim == 0 else y.T


def _union(parts):
    """D's guard from the jump guard's parts (columns): the smallest, D being their union."""
    return parts[:, 0] if parts.shape[1] == 1 else np.min(parts, axis=1)


def _combine(w, K):
    """``sum_q w[q] K[q]`` over the nonzero weights, in stage order."""
    acc = None
    for q, wq in enumerate(w):
        if wq != 0.0:
            acc = wq * K[q] if acc is None else acc + wq * K[q]
    return acc


class _Dense:
    """The continuous extensions of a batch of steps: ``y(t_old + th h)`` row by row."""

    __slots__ = ("t0", "h", "r1", "r2", "r3", "r4", "r5")

    def __init__(self, t0, h, r1, r2, r3, r4, r5):
        self.t0, self.h, self.r1, self.r2, self.r3, self.r4, self.r5 = t0, h, r1, r2, r3, r4, r5

    def take(self, idx):
        return _Dense(self.t0[idx], self.h[idx], self.r1[idx], self.r2[idx], self.r3[idx], self.r4[idx],
                      self.r5[idx])

    def at_t(self, t):
        """One time per row: shape (m, n)."""
        th = ((t - self.t0) / self.h)[:, None]
        s = 1.0 - th
        return self.r1 + th * (self.r2 + s * (self.r3 + th * (self.r4 + s * self.r5)))

    def coef(self, idx):
        """The rows ``idx`` as one array ``[t_old, h, r1, ..., r5]`` each (for a solution's dense output)."""
        return np.concatenate([self.t0[idx, None], self.h[idx, None], self.r1[idx], self.r2[idx], self.r3[idx],
                               self.r4[idx], self.r5[idx]], axis=1)

    def at(self, idx, t, rep):
        """``rep`` times per row, given as ``rep`` blocks of all rows: shape (rep * m, n)."""
        d = self if rep == 1 else self.take(np.tile(idx, rep))
        return d.at_t(t)


def _illinois(g, a, b, ga, gb, crossed, tol=np.inf):
    """The crossing of ``g`` in ``(a, b]`` per row, by regula falsi with Dekker's rule and
    Anderson-Bjorck scaling (module docstring); the vectorised counterpart of
    ``hybrid.solver._illinois``, whose contract (``crossed``, ``tol``) it keeps.

    ``g(s)`` evaluates every row at its time ``s[row]`` (rows already converged are evaluated
    too and ignored: fewer array operations than selecting the open rows each time). Each row
    is refined until its bracket is within two ulps of t; a row whose secant leaves the
    bracket bisects, and no trial point comes closer than that tolerance to an end of its
    bracket (Dekker's rule, as in Brent's method), which closes the bracket once the secant
    has converged: about 8 guard evaluations per event on the bouncing ball instead of 26.
    """
    a, b, ga, gb = a.copy(), b.copy(), ga.copy(), gb.copy()
    m = a.size
    xtol = 2 * np.spacing(np.maximum(np.abs(a), np.abs(b)))
    side = np.zeros(m, dtype=np.int8)
    b_pos = gb > 0.0
    out = np.full(m, np.nan)
    open_ = np.ones(m, dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for _ in range(300):
            open_ &= (b - a) > xtol
            if not open_.any():
                break
            w = b - a
            c = b - gb * w / (gb - ga)
            half = a + 0.5 * w
            # never closer than xtol to an end (Dekker's rule): once the moving end has converged,
            # the next point straddles the root and closes the bracket, instead of one-sided
            # secant steps or bisections (a secant that lands on the end itself)
            c = np.where((gb != ga) & np.isfinite(c) & (w > 2 * xtol), np.clip(c, a + xtol, b - xtol), half)
            c = np.where(open_, c, b)
            gc = g(c)
            z = open_ & (gc == 0.0)
            if z.any():
                out[z] = c[z]
                open_ &= ~z
            on_b = open_ & ((gc > 0.0) == b_pos)
            on_a = open_ & ~on_b
            # Anderson-Bjorck: the end that stays twice is scaled by 1 - g(c)/g(replaced end)
            # (0.5, Illinois, when that is not positive); converges in far fewer steps than a fixed
            # 0.5 when the bracket is wide on a convex guard (a long carried step)
            mb = 1.0 - gc / gb
            mb = np.where(mb > 0.0, mb, 0.5)
            ma = 1.0 - gc / ga
            ma = np.where(ma > 0.0, ma, 0.5)
            ga = np.where(on_b & (side == -1), ga * mb, ga)
            gb = np.where(on_a & (side == 1), gb * ma, gb)
            b = np.where(on_b, c, b)
            gb = np.where(on_b, gc, gb)
            a = np.where(on_a, c, a)
            ga = np.where(on_a, gc, ga)
            side = np.where(on_b, np.int8(-1), np.where(on_a, np.int8(1), side))
        # one last secant point inside each final bracket; the candidate nearest the root unless
        # the crossed side is required
        rest = np.isnan(out)
        best = np.where(rest, b, out)
        gbest = np.abs(gb)
        c = b - gb * (b - a) / (gb - ga)
        cand = rest & (gb != ga) & (b > a) & (a < c) & (c < b)
        if cand.any():
            gc = g(np.where(cand, c, b))
            z = cand & (gc == 0.0)
            best = np.where(z, c, best)
            on_b = (gc > 0.0) == b_pos
            # a candidate on a's side only within tol of zero (as hybrid.solver._illinois: where the
            # guard steps across zero, the point before the step is not in the set)
            better = cand & ~z & (on_b | ((not crossed) & (np.abs(gc) <= tol))) \
                & ((np.abs(gc) < gbest) | (on_b & (np.abs(gc) <= gbest)))
            best = np.where(better, c, best)
            gbest = np.where(better, np.abs(gc), gbest)
            rest &= ~z
    if not crossed:
        use_a = rest & (np.abs(ga) < gbest) & (np.abs(ga) <= tol)
        best = np.where(use_a, a, best)
    return best
