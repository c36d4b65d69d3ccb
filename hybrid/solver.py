"""The event-driven integrator for hybrid systems.

:func:`solve` integrates ``x' = f(x)`` while ``x`` is in C with one of the ODE
solvers of :mod:`scipy.integrate` (the ``OdeSolver`` classes that
:func:`scipy.integrate.solve_ivp` is built on: ``RK45``, ``RK23``, ``DOP853``,
``Radau``, ``BDF``, ``LSODA`` or any ``OdeSolver`` subclass), locates the instant
the flow leaves C or enters D by root finding on the sets' signed guards, and
applies ``x+ = g(x)``.

Why step the solver ourselves instead of calling ``solve_ivp`` with events:
``solve_ivp`` checks event signs only at step ends (two crossings inside one
step are lost), fires at once on a guard that is zero at the start (so every
restart on a boundary re-triggers), and rebuilds its bookkeeping on every call.
Driving the same solver classes step by step lets us scan each step's dense
output, trigger half-open, and restart cheaply. The integration itself is
scipy's.

Semantics (docs/hybrid.md puts them beside HyEQ's)
---------------------------------------------------
Membership
    ``x`` is in a set when its guard is ``<= set_tol``.
Priority in C ∩ D
    ``"jump"`` (default): jump. ``"flow"``: flow, and jump only when the flow
    leaves C. ``"random"``: a fair coin from ``rng`` at each decision point and
    each time a flow enters D. Also :class:`Priority` (names case-insensitive).
Events
    A flow stops when its C guard turns positive (leaves C) or, with jump
    priority, when its D guard turns ``<= 0`` from positive (enters D). The
    instant is located on the step's dense output by the Illinois variant of
    regula falsi to two ulps of t (the point nearest the root; for leaving C
    one that has left). A jump happens because the event fired, even if the
    located state sits 1e-15 on the wrong side of the boundary; but never
    from a point outside D by more than ``set_tol``: where the D guard steps
    across zero (a flow map or guard switched by a clock *state*, an ulp away
    from the solver's t), the point on D's side of the step is taken.
Half-open triggering
    After a jump the new state re-enters D at once only if it is inside D by
    more than ``set_tol``, or if the jump itself moved it onto D's boundary
    (so ``D = {1} ∪ {2}`` works). A guard that was zero before the jump and is
    still zero after it does not fire again unless the flow really crosses it.
Missed crossings and grazing
    Each accepted step's dense output is sampled at ``event_scan`` interior
    points (default 4) besides its end. Where the D guard's samples have an
    interior minimum (its rate along the flow changes sign) that could reach
    zero, the minimum is located (bounded Brent) and its value checked: D is
    closed, so touching it (a tangential contact, to within ``set_tol``) or
    crossing it twice in one step (a thin set) is a jump at any step size.
    Out of reach: a dip narrower than the sample spacing that leaves no
    minimum among the samples (superposed on a monotone trend), and more than
    one dip between two samples; bound ``max_step`` for a guarantee.
Zeno, bursts and stalls (invariant under a shift of time and the horizon)
    Flow lengths are compared with ``spacing(t)`` and with each other, never
    with ``t_span``. *Accumulation*: after at least 10 consecutive
    shrinking flows (each shorter than the one before by more than
    ``64 spacing(t)``; equal flows, e.g. a periodic timer's, start a new run)
    whose geometric trend (ratio r <= 0.999 over the
    last 8) puts the accumulation point ``t* = t + L r / (1 - r)`` within
    ``zeno_ratio`` of the run's duration, or once such a run reaches flows of
    ``64 spacing(t)`` (numerically instantaneous), the run ends ZENO with
    ``t*`` in ``solution.zeno_time`` (or continues from ``on_zeno``). Flows
    that shrink in pairs (``L, L, rL, rL, ...``: two subsystems jumping in
    turn) are read the same way after 20 flows each shorter than the one two
    before, the trend over the last 8 pairs (the same rate in both halves). *Bursts*
    of instantaneous jumps are legitimate and run on (HyEQ runs them to its
    jump limit), unless after ``zeno_jumps`` of them the state repeats
    (chattering at one instant) or the burst reaches ``100 zeno_jumps``.
    *Stalls*: ``1000`` consecutive steps below ``1e-6`` of the flow's largest
    step end STALL (e.g. ``x' = -sign(x)``); ``max_steps`` bounds the total.
Non-finite values and failures
    A flow map returning NaN/inf, or a non-finite state, ends BLOWUP if the
    state was escaping (``|x|`` grew past ``1e6`` times its scale
    ``max(|x_start|, atol/rtol)``: a finite-time escape such as ``x' = x^2``),
    NONFINITE otherwise; a step-size collapse in the ODE solver ends STALL (or
    BLOWUP when escaping); other solver failures SOLVER_FAILED with scipy's
    message. A guard of C or D that returns NaN, at a scan sample or where an
    event is located, ends NONFINITE naming the set, at the step's last sample
    where both guards were numbers (no jump is taken from a point the guard
    cannot place). On ``t_span=(t0, inf)`` a run that nothing ends grows its
    step until time overflows: NONFINITE, "time overflowed the float range".
    Exceptions raised by the user's maps propagate unchanged, with a
    note (PEP 678) naming the map, t, j and x.
"""

from __future__ import annotations

import enum
import math
import numbers

import numpy as np
from scipy.integrate import BDF, DOP853, LSODA, RK23, RK45, OdeSolution, OdeSolver, Radau
from scipy.optimize import brentq, minimize_scalar

from .solution import FlowSegment, HybridSolution, TerminationCause, _poly_evaluator, _rk_parts
from .system import HybridSystem, _as_state, _real, check_functions

__all__ = ["solve", "METHODS", "PRIORITIES", "Priority", "check_functions"]

#: The ODE methods ``solve(method=)`` takes by name (scipy.integrate's), or give an OdeSolver subclass.
METHODS = {"RK23": RK23, "RK45": RK45, "DOP853": DOP853, "Radau": Radau, "BDF": BDF, "LSODA": LSODA}
#: Where C and D overlap: jump first (HyEQ rule 1), flow first (rule 2), or either at random (rule 3).
PRIORITIES = ("jump", "flow", "random")


class Priority(str, enum.Enum):
    """What to do in C ∩ D (HyEQ's ``rule``: 1 = jump priority, 2 = flow priority, 3 = random).

    A ``str`` enum: ``Priority.FLOW == "flow"``; ``Priority("Flow")`` and
    ``Priority("FLOW")`` work too (names are case-insensitive).
    """

    JUMP = "jump"
    FLOW = "flow"
    RANDOM = "random"

    @classmethod
    def _missing_(cls, value):
        if isinstance(value, str):
            for m in cls:
                if m.value == value.strip().lower():
                    return m
        return None

    def __str__(self):
        return self.value


_EPS = np.finfo(float).eps

#: scipy's explicit Runge-Kutta solvers (see _Run._flow)
_EXPLICIT_RK = (RK23, RK45, DOP853)

# outcome of one flow
_F_TEND, _F_LEAVE_C, _F_ENTER_D, _F_END = range(4)

#: consecutive shrinking flows before an accumulation can be declared
_ZENO_MIN_RUN = 10
#: The paired rule's trend is read over this many pairs (flows compared 2 * _PAIR_SPAN apart).
_PAIR_SPAN = 8
#: a flow this many spacings of t long (or shorter) is numerically instantaneous
_ZERO_ULPS = 64.0
#: steps below this fraction of the flow's largest step count toward a stall
_STALL_RATIO = 1e-6
#: consecutive collapsed steps that end a flow with STALL
_STALL_STEPS = 1000
#: growth of |x| over its scale that makes a non-finite value or a step collapse a finite-time escape
_ESCAPE = 1e6
#: a carried step never exceeds this multiple of the longest flow so far (bites only where steps
#: would grow without bound, e.g. on t_span=(t0, inf); never on ordinary runs)
_CARRY = 1e3


class _NonFinite(Exception):
    def __init__(self, t, y, what):
        super().__init__(what)
        self.t, self.y, self.what = t, y, what


class _NanGuard(Exception):
    """A guard returned NaN while an event was located (neither inside its set nor outside)."""

    def __init__(self, which, t, y):
        super().__init__(which)
        self.which, self.t, self.y = which, t, y


def _guard_number(h, y, t, j, which):
    """The guard ``h`` of ``which`` set at ``(y, t, j)`` as a float; :class:`_NanGuard` if it is NaN."""
    v = float(h(y, t, j))
    if v != v:
        raise _NanGuard(which, t, y)
    return v


def _note(exc, what, t, j, x):
    """Add a PEP 678 note naming the map and the hybrid time and state; the exception itself is kept."""
    try:
        xs = np.asarray(x, dtype=float).tolist()
    except Exception:  # noqa: BLE001 - the note is best effort
        xs = x
    if hasattr(exc, "add_note"):
        exc.add_note(f"raised by {what} at t={float(t)!r}, j={j}, x={xs}")
    return exc


def _evaluator(sol):
    """A fast scalar-time evaluator of one step's dense output.

    scipy's RkDenseOutput builds its power vector with np.tile and cumprod on
    every call, which dominates event location; for the explicit Runge-Kutta
    interpolants (``y_old + h Q [x, x^2, ...]``) we evaluate the same
    polynomial directly. Other interpolants are called as they are.
    """
    parts = _rk_parts(sol)
    if parts is None:
        return sol
    Q, t_a, h, y_old = parts
    h_f = float(h)
    n, order = Q.shape
    if n * order <= 48:
        # small systems: plain floats beat numpy's per-call overhead
        rows, y0 = Q.tolist(), y_old.tolist()
        rng = range(order - 1, -1, -1)

        def ev(t):
            x = (t - t_a) / h_f
            out = []
            for row, yk in zip(rows, y0):
                acc = 0.0
                for i in rng:
                    acc = (acc + row[i]) * x
                out.append(yk + h_f * acc)
            return np.array(out)
        return ev

    return _poly_evaluator(sol, parts)


def _is_int(v):
    return isinstance(v, numbers.Integral) and not isinstance(v, bool)


def _check_options(system, x0, t_span, j_max, j0, priority, method, rtol, atol, max_step, first_step,
                   event_scan, set_tol, zeno_jumps, zeno_time, zeno_ratio, on_zeno, max_steps):
    if not isinstance(system, HybridSystem):
        raise TypeError(f"system must be a hybrid.HybridSystem, got {type(system).__name__}")
    x0 = system.check_state(x0)
    big = float(np.max(np.abs(x0))) if x0.size else 0.0
    if big > 1e150:
        raise ValueError(f"x0 has a component of magnitude {big:.3g} > 1e150: its square overflows, so no "
                         "error estimate of the ODE solver is meaningful; rescale the state")
    t0, tf = _check_span(t_span, j_max, j0)
    try:
        priority = Priority(priority).value
    except ValueError:
        raise ValueError(f"priority must be one of {', '.join(PRIORITIES)} (or hybrid.Priority), "
                         f"got {priority!r}") from None
    if isinstance(method, str):
        if method not in METHODS:
            raise ValueError(f"method must be one of {', '.join(METHODS)} or an OdeSolver subclass, got {method!r}")
        method = METHODS[method]
    elif not (isinstance(method, type) and issubclass(method, OdeSolver)):
        raise ValueError(f"method must be one of {', '.join(METHODS)} or an OdeSolver subclass, got {method!r}")
    _check_steps(x0.size, t0, tf, rtol, atol, set_tol, max_step, first_step, event_scan, zeno_jumps, zeno_ratio,
                 max_steps)
    if zeno_time is not None and not (isinstance(zeno_time, numbers.Real) and zeno_time >= 0):
        raise ValueError(f"zeno_time must be >= 0 or None, got {zeno_time!r}")
    if on_zeno is not None and not callable(on_zeno):
        raise TypeError(f"on_zeno must be None or a callable (x, t, j) -> state, got {type(on_zeno).__name__}")
    return x0, t0, tf, method, priority


def _check_span(t_span, j_max, j0):
    """``(t0, t_end)`` of a checked ``t_span``, with ``j_max`` and ``j0`` checked (solve, solve_ensemble)."""
    try:
        t0, tf = (float(v) for v in t_span)
    except (TypeError, ValueError):
        raise ValueError(f"t_span must be a pair (t0, t_end) of numbers, got {t_span!r}") from None
    if not math.isfinite(t0) or math.isnan(tf):
        raise ValueError(f"t_span must start at a finite time and end at a number or inf, got {t_span!r}")
    if tf < t0:
        raise ValueError(f"t_span must have t_end >= t0, got {t_span!r}")
    if j_max is None or isinstance(j_max, bool) or not isinstance(j_max, numbers.Real):
        raise TypeError(f"j_max must be a non-negative integer or inf, got {j_max!r}")
    if math.isnan(j_max) or j_max < 0 or (j_max != math.inf and int(j_max) != j_max):
        raise ValueError(f"j_max must be a non-negative integer or inf, got {j_max!r}")
    if tf == math.inf and j_max == math.inf:
        raise ValueError("t_span=(t0, inf) needs a finite j_max (with both infinite the run need not end)")
    if not _is_int(j0):
        raise TypeError(f"j0 must be an integer (the jump counter of x0), got {j0!r}")
    if j0 < 0:
        raise ValueError(f"j0 must be >= 0 (a hybrid time domain's j is a natural number), got {j0!r}")
    return t0, tf


def _check_steps(n, t0, tf, rtol, atol, set_tol, max_step, first_step, event_scan, zeno_jumps, zeno_ratio,
                 max_steps):
    """Check the tolerances and step options of a run of ``n`` states on ``[t0, tf]`` (solve,
    solve_ensemble); returns ``atol`` as an array (a scalar or one per state)."""
    for name, v in (("rtol", rtol), ("set_tol", set_tol)):
        if not (isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a positive finite number, got {v!r}")
    try:
        a = np.asarray(atol, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"atol must be a positive finite number or one per state, got {atol!r}") from None
    if a.ndim > 1 or (a.ndim == 1 and a.size != n) or not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise ValueError(f"atol must be a positive finite number or {n} of them, got {atol!r}")
    scale = max(abs(t0), abs(tf) if math.isfinite(tf) else 0.0)
    floor = 1024 * float(np.spacing(scale)) if scale > 0 else 0.0
    if not (isinstance(max_step, numbers.Real) and max_step > 0) or math.isnan(max_step) or max_step < floor:
        raise ValueError(f"max_step must be positive and at least 1024 spacings of t ({floor:.3g} on this "
                         f"t_span, or no step can advance t), got {max_step!r}")
    if first_step is not None and not (isinstance(first_step, numbers.Real) and 0 < first_step < math.inf):
        raise ValueError(f"first_step must be positive and finite, or None, got {first_step!r}")
    if not _is_int(event_scan) or event_scan < 0:
        raise ValueError(f"event_scan must be a non-negative integer, got {event_scan!r}")
    if not _is_int(zeno_jumps) or zeno_jumps < 2:
        raise ValueError(f"zeno_jumps must be an integer >= 2, got {zeno_jumps!r}")
    if not (isinstance(zeno_ratio, numbers.Real) and 0 < zeno_ratio < 1):
        raise ValueError(f"zeno_ratio must be a number in (0, 1), got {zeno_ratio!r}")
    if not _is_int(max_steps) or max_steps < 1:
        raise ValueError(f"max_steps must be a positive integer, got {max_steps!r}")
    return a


def solve(system, x0, t_span, j_max=10**6, *, j0=0, priority="jump", method="RK45", rtol=1e-6, atol=1e-9,
          max_step=np.inf, first_step=None, event_scan=4, set_tol=1e-9, zeno_jumps=50, zeno_time=None,
          zeno_ratio=1e-6, on_zeno=None, max_steps=10**6, rng=None, dense_output=True, solver_options=None,
          check=True, stop=None, event_locate="illinois"):
    """Solve a hybrid system from ``x0`` on ``t_span`` with at most ``j_max`` jumps (HyEQ: ``HybridSystem.solve``).

    Parameters
    ----------
    system : HybridSystem
    x0 : array_like, shape (n,), or HybridSolution
        Initial state. A :class:`HybridSolution` continues that solution from its last point
        ``(x, t, j)``: ``t0`` and ``j0`` are taken from it (``t_span`` may then be just
        ``t_end``), and a jump it ended with counts for half-open triggering, so the
        continued arc is the arc of one solve (the Zeno rules' history starts afresh, so an
        accumulation is declared some jumps later: docs/hybrid.md, *Known limits*).
    t_span : (float, float)
        ``(t0, t_end)`` in the system's time unit; ``t_end`` may be ``inf`` if ``j_max`` is
        finite (HyEQ ``tspan``).
    j_max : int or inf
        Stop after this many jumps (J_END), counted from ``j0`` (HyEQ ``jspan = [j0, j0 + j_max]``).
        ``0`` makes no jump.
    j0 : int
        Jump counter of ``x0`` (HyEQ ``jspan(1)``).
    priority : {"jump", "flow", "random"} or Priority
        What to do in C ∩ D (HyEQ ``rule``), case-insensitive.
    method : str or OdeSolver subclass
        ODE solver, as in :func:`scipy.integrate.solve_ivp`.
    rtol, atol : float or array_like
        Solver tolerances (positive, finite).
    max_step : float
        Largest step the ODE solver may take (time unit); at least 1024 spacings of ``t``.
    first_step : float, optional
        First step of every flow (default: the step the previous flow would have taken next,
        at most 1000 times the longest flow so far and at most the room to ``t_end``; scipy's
        estimate for the first flow).
    event_scan : int
        Interior points of each step at which guards are sampled in addition to the step's
        end (0: step ends only, and no grazing checks inside steps).
    set_tol : float
        Absolute tolerance on guard values for membership in C and D.
    event_locate : {"illinois", "dekker"}
        How a crossing found in a step is located (both to two ulps of t, on the crossed side):
        ``"illinois"`` (the default) is regula falsi with Illinois scaling; ``"dekker"`` adds
        Dekker's rule (no trial point closer than the tolerance to an end of the bracket) and
        Anderson-Bjorck scaling, as :func:`hybrid.solve_ensemble` locates. ``"dekker"`` needs far
        fewer guard evaluations where a guard is nearly linear in t near its crossing (a
        sampled-data timer: 1 per event instead of 38, each jump about 1.8x faster), and about
        as many elsewhere (the bouncing ball: 21 against 22). The default stays because a
        solution's event times are part of its results: the two differ by up to two ulps of t,
        which can decide a run balanced on a knife edge (a chattering contact that ends Zeno or
        not), so results made with the default are reproduced with it.
    zeno_jumps : int
        Length of a burst of instantaneous jumps after which a repeating state is judged
        chattering (ZENO); a burst ends ZENO regardless at ``100 * zeno_jumps``.
    zeno_time : float, optional
        Also end ZENO when ``zeno_jumps`` consecutive jumps span at most this much time
        (absolute; the old rule, off by default).
    zeno_ratio : float
        An accumulation of jumps is declared when the extrapolated time left to it is at most
        this fraction of the contracting run's duration.
    on_zeno : callable, optional
        ``on_zeno(x, t, j) -> x_next``: a Zeno completion. At a detected accumulation the
        solution jumps at the estimated Zeno time ``t*`` (its last flow carries the state on
        to ``t*``) to ``x_next`` and goes on; without it the run stops with ZENO.
    max_steps : int
        Total accepted ODE steps after which the run ends with STEP_LIMIT.
    rng : int or numpy.random.Generator, optional
        Seed or generator for ``priority="random"``.
    dense_output : bool
        Keep each flow's continuous interpolant in ``solution.segments``.
    solver_options : dict, optional
        Extra keyword arguments for the OdeSolver (e.g. ``jac`` for Radau/BDF).
    check : bool
        Run :func:`check_functions` on ``x0`` first (f, every guard, and g if ``x0`` is in D).
    stop : callable, optional
        ``stop(x, t, j) -> bool``: a terminal condition. Evaluated at ``x0``, at the end of every
        accepted ODE step and after every jump; the first time it is true the run ends there
        with ``TerminationCause.STOPPED`` (the solution keeps everything up to that point, and
        can be continued by passing it back as ``x0``). It is not located between steps: the
        run stops at the first step end or jump at which it holds (use it for "nothing after
        this matters", e.g. a settled verdict, not for an event that needs its exact time:
        that is a jump set). It may keep state of its own (it is called in time order).

    Returns
    -------
    HybridSolution
        ``termination`` and ``message`` say why it ended; ``zeno_time`` is the estimated
        accumulation time for ZENO.
    """
    prev = None
    if isinstance(x0, HybridSolution):
        prev = x0
        if not isinstance(t_span, (tuple, list, np.ndarray)):
            t_span = (prev.t_final, t_span)
        j0 = prev.j_final
        x0 = prev.x_final
    x0, t0, tf, method_cls, priority = _check_options(
        system, x0, t_span, j_max, j0, priority, method, rtol, atol, max_step, first_step, event_scan,
        set_tol, zeno_jumps, zeno_time, zeno_ratio, on_zeno, max_steps)
    if prev is not None and t0 != prev.t_final:
        raise ValueError(f"t_span must start at the continued solution's t_final={prev.t_final!r}, got {t0!r}")
    if stop is not None and not callable(stop):
        raise TypeError(f"stop must be None or a callable (x, t, j) -> bool, got {type(stop).__name__}")
    if event_locate not in _LOCATORS:
        raise ValueError(f"event_locate must be one of {', '.join(map(repr, _LOCATORS))}, got {event_locate!r}")
    if check:
        check_functions(system, x0, t0, j0, jump=None, tol=set_tol)
    run = _Run(system, method_cls, t0, tf, j_max, int(j0), priority, rtol, atol, max_step, first_step,
               int(event_scan), set_tol, int(zeno_jumps), zeno_time, float(zeno_ratio), on_zeno, int(max_steps),
               rng, dense_output, dict(solver_options or {}))
    x_minus = None
    if prev is not None and prev.jump_count and len(prev.t) >= 2 and prev.j[-2] == prev.j[-1] - 1 \
            and prev.t[-2] == prev.t[-1]:
        x_minus = np.array(prev.x[-2], dtype=float)
    run.stop = stop
    run.dekker = event_locate == "dekker"
    if prev is not None:
        run._next_h = getattr(prev, "_resume_h", None)
        run._last_L = getattr(prev, "_resume_L", None)
    return run.execute(x0, x_minus)


class _Run:
    """State of one call to :func:`solve` (kept off the public API)."""

    def __init__(self, system, method_cls, t0, tf, j_max, j0, priority, rtol, atol, max_step, first_step,
                 event_scan, set_tol, zeno_jumps, zeno_time, zeno_ratio, on_zeno, max_steps, rng,
                 dense_output, solver_options):
        self.system = system
        self.f = system._f
        self.g = system._g
        self.hc = system.flow_set.guard()
        self.hd = system.jump_set.guard()
        self.c_const = system.flow_set.constant
        self.d_const = system.jump_set.constant
        self.method_cls = method_cls
        self.t0, self.tf = t0, tf
        self.j_max = j_max
        self.j0 = j0
        self.priority = priority
        self.rtol, self.atol = rtol, atol
        self.atol_max = float(np.max(atol))
        self.max_step, self.first_step = max_step, first_step
        self.scan = (np.arange(1, event_scan + 1) / (event_scan + 1)).tolist() if event_scan else None
        self.graze = event_scan > 0
        self.tol = set_tol
        self.zeno_jumps = zeno_jumps
        self.zeno_time = None if zeno_time is None else float(zeno_time)
        self.zeno_ratio = zeno_ratio
        self.on_zeno = on_zeno
        self.max_steps = max_steps
        self.rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        self.dense = dense_output or event_scan > 0
        self.keep_dense = dense_output
        self.solver_options = solver_options
        self.dekker = False           # event_locate="dekker" (solve sets it)
        self.nfev = 0
        self.nsteps = 0
        self.reuse_step = True
        self.stop = None
        self._next_h = None
        self._last_L = None          # length of the longest flow so far
        self._rk = None              # the explicit Runge-Kutta solver of the flows so far (see _restart)
        # Zeno bookkeeping
        self._flows = []             # lengths of the current run of shrinking flows
        self._run_start = None       # start time of that run
        self._burst = 0              # consecutive instantaneous jumps
        self._burst_seen = set()
        self._run_n = 0
        # flows that shrink in pairs (L, L, rL, rL, ...: two subsystems that jump in turn), whose
        # equal neighbours break every run above: each flow shorter than the one two before
        self._pair_flows = []        # the last 2 * _PAIR_SPAN + 1 flows
        self._pair_n = 0
        self._pair_start = None
        self._recent = []            # jump times, for the optional absolute zeno_time rule

    # -- decisions ---------------------------------------------------------------
    def _gc(self, x, t, j):
        return -math.inf if self.c_const is True else (math.inf if self.c_const is False else float(self.hc(x, t, j)))

    def _gd(self, x, t, j):
        return -math.inf if self.d_const is True else (math.inf if self.d_const is False else float(self.hd(x, t, j)))

    def _arrived_in_d(self, x_minus, x_plus, t, j):
        """Half-open rule for a state on D's boundary right after a jump.

        Each atom of D that sits on its zero level both before and after the
        jump (the boundary the event was located on) counts as not satisfied;
        atoms the jump moved onto their boundary count as satisfied.
        """
        tol = self.tol
        vals = []
        for atom in self.system.jump_set.atoms():
            g = atom.guard()
            after = float(g(x_plus, t, j))
            before = float(g(x_minus, t, j - 1))
            if abs(after) <= tol and abs(after - before) <= tol:
                after = math.inf
            vals.append(after)
        return self.system.jump_set.combine(vals) <= tol

    def _coin(self):
        return bool(self.rng.random() < 0.5)

    def _scale(self, x):
        return max(float(np.max(np.abs(x))), self.atol_max / self.rtol)

    # -- Zeno: a rule on flow lengths, relative to spacing(t) and to each other ---------------------
    def _zeno(self, L, t, x, j):
        """Update the bookkeeping with the flow of length L that ended with a jump at t.

        Returns None, or (message, t_star) for an accumulation/chattering.
        """
        eps0 = _ZERO_ULPS * math.ulp(abs(t))
        zero = L <= eps0
        flows = self._flows
        # a run is of shrinking flows: a flow as long as the one before (to within eps0: a periodic
        # timer's samples) is no step toward an accumulation and starts a new run, or a sampler's
        # steady flows followed by one simultaneous pair of jumps would read as Zeno
        if flows and (zero or L < flows[-1] - eps0):
            flows.append(L)
            if len(flows) > 64:
                del flows[0]
                self._run_n += 1
            else:
                self._run_n = len(flows)
        else:
            flows[:] = [L]
            self._run_n = 1
            self._run_start = t - L
        pairs = self._pair_flows
        if len(pairs) >= 2 and (zero or L < pairs[-2] - eps0):
            self._pair_n += 1
        else:
            self._pair_n = 1
            self._pair_start = t - L
        if not zero:                 # the trend is read on flows of a length (a burst adds none)
            pairs.append(L)
            if len(pairs) > 2 * _PAIR_SPAN + 1:
                del pairs[0]
        if self.zeno_time is not None:
            self._recent.append(t)
            if len(self._recent) > self.zeno_jumps:
                del self._recent[0]
            if len(self._recent) == self.zeno_jumps and self._recent[-1] - self._recent[0] <= self.zeno_time:
                return (f"{self.zeno_jumps} jumps within {self._recent[-1] - self._recent[0]:.3g} "
                        f"(zeno_time {self.zeno_time:.3g})"), t
        if zero:
            self._burst += 1
            key = x.tobytes()
            if self._run_n - self._burst >= _ZENO_MIN_RUN:
                return (f"accumulation of jumps: {self._run_n} shrinking flows reached "
                        f"numerically zero length at t"), t
            if self._pair_n - self._burst >= 2 * _ZENO_MIN_RUN and self._pair_rate() is not None:
                return (f"accumulation of jumps: {self._pair_n - self._burst} flows contracting in pairs "
                        f"reached numerically zero length at t"), t
            if self._burst >= self.zeno_jumps and key in self._burst_seen:
                return f"chattering: a burst of {self._burst} instantaneous jumps with a repeating state", t
            if self._burst >= 100 * self.zeno_jumps:
                return f"a burst of {self._burst} instantaneous jumps did not end", t
            self._burst_seen.add(key)
            return None
        self._burst = 0
        self._burst_seen.clear()
        if self._run_n >= _ZENO_MIN_RUN:
            m = min(8, len(flows) - 1)
            first = flows[-1 - m]
            if first > 0:
                r = (L / first) ** (1.0 / m)
                if r <= 0.999:
                    rest = L * r / (1.0 - r)
                    if rest <= self.zeno_ratio * (t - self._run_start):
                        return (f"accumulation of jumps: {self._run_n} contracting flows (ratio {r:.4g}), "
                                f"{rest:.3g} left to the Zeno time"), t + rest
        if self._pair_n >= 2 * _ZENO_MIN_RUN:
            rho = self._pair_rate()
            if rho is not None:
                rest = (L + pairs[-2]) * rho / (1.0 - rho)
                if rest <= self.zeno_ratio * (t - self._pair_start):
                    return (f"accumulation of jumps: {self._pair_n} flows contracting in pairs (ratio "
                            f"{rho:.4g} a pair), {rest:.3g} left to the Zeno time"), t + rest
        return None

    def _pair_rate(self):
        """The per-pair rate of the last ``2 _PAIR_SPAN + 1`` flows of a length, if they shrink at
        one geometric rate (:func:`_steady_trend` over both halves) by at least 0.999 a flow; else None."""
        pairs = self._pair_flows
        if len(pairs) < 2 * _PAIR_SPAN + 1:
            return None
        return _pair_rate_of(pairs[0], pairs[_PAIR_SPAN], pairs[-1])

    # -- main loop ---------------------------------------------------------------
    def execute(self, x0, x_minus0=None):
        t, j, x = self.t0, self.j0, x0
        seg_t, seg_x, seg_dense = [t], [x], []
        T, J, X = [], [], []          # finished segments' samples
        segments = []
        labels = []
        n = x0.size
        self._t_now, self._j_now, self._x_now = t, j, x

        # the state's membership at the current decision point
        gc = self._gc(x, t, j)
        gd = self._gd(x, t, j)
        in_c = gc <= self.tol
        if x_minus0 is not None:
            in_d = gd < -self.tol or (gd <= self.tol and self._arrived_in_d(x_minus0, x, t, j))
        else:
            in_d = gd <= self.tol
        d_outside_start = not in_d    # for the first flow's D-entry detection
        cause, message = None, ""
        if self._stopped(x, t, j):
            cause, message = self._stop_cause(t, j)
            return self._finish(cause, message, j, seg_t, seg_x, seg_dense, T, J, X, segments, labels, n, None)
        try:
            cause, message, t, j, x, seg_t, seg_x, seg_dense, zeno_t = self._loop(
                t, j, x, gc, gd, in_c, in_d, d_outside_start, seg_t, seg_x, seg_dense, T, J, X, segments, labels)
        except Exception as exc:  # noqa: BLE001 - name a guard that returned no number, then re-raise
            _explain_guard(exc, self.system, self._t_now, self._j_now, self._x_now)
            raise
        return self._finish(cause, message, j, seg_t, seg_x, seg_dense, T, J, X, segments, labels, n, zeno_t)

    def _loop(self, t, j, x, gc, gd, in_c, in_d, d_outside_start, seg_t, seg_x, seg_dense, T, J, X, segments,
              labels):
        n = x.size
        zeno_t = None
        completions = 0
        cause, message = None, ""
        while True:
            self._t_now, self._j_now, self._x_now = t, j, x
            # ---- decide: jump, flow, or stop -------------------------------------
            if in_d and (not in_c or self.priority == "jump" or (self.priority == "random" and self._coin())):
                do_jump = True
            elif in_c:
                do_jump = False
            else:
                cause = TerminationCause.NOT_IN_C_OR_D
                message = (f"the state is in neither C nor D at t={t:.17g}, j={j}: x={x.tolist()} "
                           f"(C guard {gc:.3g}, D guard {gd:.3g}, set_tol {self.tol:g})")
                break

            if not do_jump:
                if t >= self.tf:
                    cause, message = TerminationCause.T_END, f"reached t_end={self.tf:g}"
                    break
                outcome, t_new, x_new, info = self._flow(t, x, j, seg_t, seg_x, seg_dense, d_outside_start, gd)
                t, x = t_new, x_new
                if outcome == _F_END:
                    cause, message = info
                    break
                if seg_t[-1] - seg_t[0] > (self._last_L or 0.0):
                    self._last_L = seg_t[-1] - seg_t[0]
                if outcome == _F_TEND:
                    cause, message = TerminationCause.T_END, f"reached t_end={self.tf:g}"
                    break
                if outcome == _F_ENTER_D:
                    # in C and D: the next decision reads neither guard value (a random-priority flow
                    # from here evaluates the D guard itself: None is "not known")
                    in_c, in_d = True, True
                    gc = gd = None
                    continue
                # left C: jump if in D (event-located points count with tolerance)
                gc = self._gc(x, t, j)
                gd = self._gd(x, t, j)
                in_c = False
                in_d = gd <= self.tol
                if not in_d:
                    zero = seg_t[0] == t
                    cause = TerminationCause.NOT_IN_C_OR_D
                    message = (f"the flow {'leaves C at once' if zero else 'left C'} at t={t:.17g}, j={j}, "
                               f"outside D: x={x.tolist()}")
                    break
                continue

            # ---- jump -------------------------------------------------------------
            if j - self.j0 >= self.j_max:
                cause, message = TerminationCause.J_END, f"reached j_max={self.j_max} (j={j})"
                break
            x_minus = x
            try:
                x_plus = self.g(x, t, j)
            except Exception as exc:  # noqa: BLE001 - the user's exception, with a note
                raise _note(exc, "jump_map", t, j, x)
            x_plus = _as_state(x_plus, n, "jump_map", t, j, x)
            if x_plus is x_minus:
                x_plus = x_plus.copy()
            L = seg_t[-1] - seg_t[0]
            # close the segment j
            segments.append(self._segment(j, seg_t, seg_x, seg_dense))
            T.extend(seg_t); J.extend([j] * len(seg_t)); X.extend(seg_x)
            labels.append(self._label(x_minus, t, j))
            j += 1
            x = x_plus
            seg_t, seg_x, seg_dense = [t], [x], []
            if not _finite(x):
                cause = TerminationCause.NONFINITE
                message = (f"the jump map returned a non-finite state at t={t:.17g}, j={j - 1}: {x.tolist()} "
                           f"(from x={x_minus.tolist()})")
                break
            if j - self.j0 >= self.j_max:
                cause, message = TerminationCause.J_END, f"reached j_max={self.j_max} (j={j})"
                break
            z = self._zeno(L, t, x, j)
            if z is not None:
                why, t_star = z
                if self.on_zeno is None or completions >= 100 or t_star >= self.tf:
                    zeno_t = t_star
                    cause = TerminationCause.ZENO
                    message = (f"Zeno: {why}; estimated Zeno time {t_star:.17g}; stopped at t={t:.17g}, "
                               f"j={j}, x={x.tolist()}")
                    break
                # Zeno completion: carry the state to t*, then jump to on_zeno's state
                completions += 1
                if t_star > t:
                    seg_t.append(t_star); seg_x.append(x)
                t = t_star
                segments.append(self._segment(j, seg_t, seg_x, seg_dense))
                T.extend(seg_t); J.extend([j] * len(seg_t)); X.extend(seg_x)
                labels.append("zeno completion")
                try:
                    xz = self.on_zeno(x, t, j)
                except Exception as exc:  # noqa: BLE001
                    raise _note(exc, "on_zeno", t, j, x)
                x_minus, x = x, _as_state(xz, n, "on_zeno", t, j, x)
                j += 1
                seg_t, seg_x, seg_dense = [t], [x], []
                self._flows.clear(); self._burst = 0; self._burst_seen.clear()
                self._pair_flows.clear(); self._pair_n = 0
                if not _finite(x):
                    cause, message = TerminationCause.NONFINITE, f"on_zeno returned a non-finite state {x.tolist()}"
                    break
            if self._stopped(x, t, j):
                cause, message = self._stop_cause(t, j)
                break
            gc = self._gc(x, t, j)
            gd = self._gd(x, t, j)
            in_c = gc <= self.tol
            in_d = gd < -self.tol or (gd <= self.tol and self._arrived_in_d(x_minus, x, t, j))
            d_outside_start = not in_d
        return cause, message, t, j, x, seg_t, seg_x, seg_dense, zeno_t

    def _finish(self, cause, message, j, seg_t, seg_x, seg_dense, T, J, X, segments, labels, n, zeno_t):
        segments.append(self._segment(j, seg_t, seg_x, seg_dense))
        T.extend(seg_t); J.extend([j] * len(seg_t)); X.extend(seg_x)
        sol = HybridSolution(np.array(T), np.array(J, dtype=int), np.array(X).reshape(len(T), n), cause,
                             message, segments, self.system.state_names, self.nfev, self.nsteps,
                             jump_labels=labels, state_units=getattr(self.system, "state_units", None),
                             time_unit=getattr(self.system, "time_unit", None), zeno_time=zeno_t)
        object.__setattr__(sol, "_resume_h", self._next_h)
        object.__setattr__(sol, "_resume_L", self._last_L)
        return sol

    def _label(self, x, t, j):
        try:
            return self.system.jump_label(x, t, j, tol=self.tol)
        except Exception:  # noqa: BLE001 - a label is never worth a failed run
            return ""

    def _segment(self, j, seg_t, seg_x, seg_dense):
        ts = np.array(seg_t)
        xs = np.array(seg_x).reshape(len(seg_t), -1)
        dense = None
        if self.keep_dense and ts.size > 1 and len(seg_dense) == ts.size - 1:
            dense = OdeSolution(ts, seg_dense[:ts.size - 1])
        ts.setflags(write=False)
        xs.setflags(write=False)
        return FlowSegment(j, ts, xs, dense)

    # -- the user's terminal condition ----------------------------------------------
    def _stopped(self, x, t, j):
        if self.stop is None:
            return False
        try:
            return bool(self.stop(x, t, j))
        except Exception as exc:  # noqa: BLE001 - the user's exception, with a note
            raise _note(exc, "stop", t, j, x)

    def _stop_cause(self, t, j):
        return TerminationCause.STOPPED, f"the stop condition held at t={t:.17g}, j={j}"

    # -- one flow ----------------------------------------------------------------
    def _nan_guard(self, which, t, y, x_start, j, ti, yi, seg_t, seg_x, seg_dense):
        """NONFINITE for a guard of ``which`` that returned NaN at ``(ti, yi)`` inside a step.

        The run ends at ``(t, y)``, the step's last sample where both guards were numbers (the
        step's start, or an interior scan sample: it is kept as the flow's last sample, and the
        step's dense output with it)."""
        if t > seg_t[-1]:
            seg_t.append(t); seg_x.append(np.array(y, dtype=float))
        elif self.keep_dense and len(seg_dense) == len(seg_t):
            seg_dense.pop()                # this step's dense output: nothing of the step is kept
        return self._end("nonfinite", t, y, x_start, j,
                         f"the {which} guard returned nan at t={float(ti)!r}, x={np.asarray(yi).tolist()}; "
                         f"the run ends at the last sample where the guards were numbers")

    def _end(self, kind, t, y, x_start, j, detail):
        """(_F_END, t, x, (cause, message)) for a flow that ended numerically."""
        y = np.asarray(y, dtype=float)
        finite = np.all(np.isfinite(y))
        escaping = (not finite) or float(np.max(np.abs(y))) >= _ESCAPE * self._scale(x_start)
        xs = y.tolist()
        if kind == "nonfinite":
            if escaping and finite:
                return _F_END, t, y, (TerminationCause.BLOWUP,
                                      f"finite-time escape: the state grew to {xs} at t={t:.17g}, j={j} "
                                      f"({detail})")
            return _F_END, t, y, (TerminationCause.NONFINITE, f"{detail} at t={t:.17g}, j={j}, x={xs}")
        if kind == "failed":
            if escaping:
                return _F_END, t, y, (TerminationCause.BLOWUP,
                                      f"finite-time escape: the state grew to {xs} at t={t:.17g}, j={j} "
                                      f"(ODE solver: {detail})")
            if "step size" in str(detail).lower():
                return _F_END, t, y, (TerminationCause.STALL,
                                      f"the step size collapsed at t={t:.17g}, j={j}, x={xs} (ODE solver: {detail})")
            return _F_END, t, y, (TerminationCause.SOLVER_FAILED, f"ODE solver failed at t={t:.17g}, j={j}: {detail}")
        if kind == "stall":
            return _F_END, t, y, (TerminationCause.STALL,
                                  f"the step size collapsed at t={t:.17g}, j={j}, x={xs}: {detail}")
        return _F_END, t, y, (TerminationCause.STEP_LIMIT,
                              f"max_steps={self.max_steps} ODE steps taken at t={t:.17g}, j={j}, x={xs}")

    def _flow(self, t0, x0, j, seg_t, seg_x, seg_dense, d_outside_start, gd0=None):
        """Integrate from (t0, x0) until an event, t_end, or failure. Appends samples to seg_*.

        ``gd0``: the D guard at ``(x0, t0, j)`` as :meth:`_gd` gave it, or None if not known."""
        f = self.f
        shape = x0.shape
        small_n = x0.size <= 8
        isfinite = math.isfinite
        calls = 0
        # on t_span=(t0, inf) scipy's step size grows until its update overflows (a RuntimeWarning
        # each): those steps run with overflow warnings off, and fun names the overflow
        unbounded = math.isinf(self.tf)

        def fun(t, y):
            nonlocal calls
            calls += 1
            # scipy's step loop never ends once its step size or trial state is NaN/inf: stop it here
            if not isfinite(t) or not (all(map(isfinite, y.tolist())) if small_n
                                       else isfinite(y.dot(y)) or _finite(y)):
                if unbounded and math.isinf(t):
                    raise _NonFinite(t, y.copy(), "time overflowed the float range (t_span ends at inf and "
                                                  "nothing ended the run first: give j_max, max_steps or stop=)")
                raise _NonFinite(t, y.copy(), "the ODE solver's trial time or state became non-finite "
                                              f"(t={float(t)!r})")
            try:
                res = f(y, t, j)
            except Exception as exc:  # noqa: BLE001 - the user's exception, with a note
                raise _note(exc, "flow_map", t, j, y)
            try:
                out = np.asarray(res, dtype=float)
            except (TypeError, ValueError):
                raise TypeError(f"flow_map must return an array of {shape[0]} numbers; at t={float(t)!r}, j={j}, "
                                f"x={y.tolist()} it returned {type(res).__name__} {res!r:.80}") from None
            if out.shape != shape:
                if res is None:                  # asarray(None) is a 0-d nan
                    raise TypeError(f"flow_map must return an array of {shape[0]} numbers; at t={float(t)!r}, "
                                    f"j={j}, x={y.tolist()} it returned None (a missing return?)")
                raise ValueError(f"flow_map returned shape {out.shape} at t={float(t)!r}, j={j}, x={y.tolist()}; "
                                 f"expected {shape} (the output shape must not change during a run)")
            # _finite's first test inline (a call less per check)
            if not (all(map(isfinite, out.tolist())) if small_n else isfinite(out.dot(out)) or _finite(out)):
                raise _NonFinite(t, y.copy(), f"the flow map returned {out.tolist()}")
            return out

        check_d = self.d_const is None and self.priority != "flow"
        check_c = self.c_const is None
        stop = self.stop
        hc, hd = self.hc, self.hd
        first = self.first_step
        if first is None and self._next_h is not None:
            first = self._next_h
            if self._last_L is not None:
                first = min(first, _CARRY * self._last_L)
        h0 = None                 # the first step, where it is ours (else scipy's estimate or option)
        if first is not None and first > 0 and "first_step" not in self.solver_options:
            room = self.tf - t0
            if room > 0:
                h0 = min(first, room, self.max_step)
        solver = self._rk
        try:
            if solver is not None and h0 is not None and _RK_STATE.issuperset(vars(solver)):
                _restart(solver, fun, t0, x0, h0)
            else:
                kw = dict(rtol=self.rtol, atol=self.atol, max_step=self.max_step, **self.solver_options)
                if h0 is not None:
                    kw["first_step"] = h0
                solver = self.method_cls(fun, t0, x0, self.tf, **kw)
        except _NonFinite as e:
            return self._end("nonfinite", t0, x0, x0, j, e.what)
        # scipy's explicit Runge-Kutta solvers evaluate only self.fun after __init__, which counts
        # nfev and passes fun's float array through np.asarray (the identity here; a vectorized
        # solver reshapes y too, so it keeps its wrapper): let them call fun directly (it counts its
        # calls). Their last stage evaluates fun at the step's end state, so fun has checked
        # solver.y already. The next flows restart this solver (_restart) instead of building one.
        direct = type(solver) in _EXPLICIT_RK and not solver.vectorized
        if direct:
            solver.fun = fun
            self._rk = solver          # restarted by the next flow if it holds only _RK_STATE then
        d_outside = d_outside_start if self.d_const is None else True
        scan = self.scan
        graze = self.graze and check_d
        # the last two D-guard samples (t, value, evaluator): an interior minimum means the rate changed sign
        if graze and d_outside:
            ga = (t0, float(hd(x0, t0, j)) if gd0 is None else gd0, None)
            gb = None
        else:
            ga = gb = None
        h_big, small = 0.0, 0
        vd_prev = None          # the D guard at the last sample (known: _locate need not evaluate it again)
        solver_ok = True
        try:
            while True:
                if solver.status != "running":
                    return _F_TEND, solver.t, solver.y, None
                if self.nsteps >= self.max_steps:
                    return self._end("limit", solver.t, solver.y, x0, j, "")
                try:
                    if unbounded:
                        with np.errstate(over="ignore", invalid="ignore"):
                            msg = solver.step()
                    else:
                        msg = solver.step()
                except _NonFinite as e:
                    return self._end("nonfinite", e.t, e.y, x0, j, e.what)
                self.nsteps += 1
                if solver.status == "failed":
                    return self._end("failed", solver.t, solver.y, x0, j, msg)
                t_old, t_new, y_new = solver.t_old, solver.t, solver.y
                if not direct and not (all(map(isfinite, y_new.tolist())) if small_n else _finite(y_new)):
                    return self._end("nonfinite", t_old, seg_x[-1], x0, j, "the ODE step returned a non-finite state")
                h = t_new - t_old
                if h > h_big:
                    h_big = h
                if h < _STALL_RATIO * h_big:
                    small += 1
                    if small >= _STALL_STEPS:
                        seg_t.append(t_new); seg_x.append(y_new.copy())
                        if self.keep_dense:
                            seg_dense.append(solver.dense_output())
                        return self._end("stall", t_new, y_new, x0, j,
                                         f"{small} consecutive steps below {_STALL_RATIO:g} of the flow's largest "
                                         f"step {h_big:.3g} (last {h:.3g}; chattering on a discontinuity of f?)")
                else:
                    small = 0
                if not (check_c or check_d or self.keep_dense):
                    seg_t.append(t_new); seg_x.append(y_new.copy())
                    if stop is not None and self._stopped(y_new, t_new, j):
                        return (_F_END, t_new, seg_x[-1], self._stop_cause(t_new, j))
                    continue
                sol = solver.dense_output() if self.dense else None
                if sol is not None and self.keep_dense:
                    seg_dense.append(sol)
                if check_c or check_d:
                    if sol is None:
                        sol = solver.dense_output()
                    ev = _evaluator(sol)
                    # sample points in this step: interior scan points, then the end
                    if scan is not None:
                        # in floats: the operations of t_old + (t_new - t_old) * np.array(scan)
                        t_a, h_f = float(t_old), float(h)
                        ts = [t_a + h_f * s for s in scan]
                        if ev is sol:
                            ys = sol(np.asarray(ts))
                            pts = [(ts[k], ys[:, k]) for k in range(len(ts))]
                        else:
                            pts = [(tk, ev(tk)) for tk in ts]
                        pts.append((t_new, y_new))
                    else:
                        pts = ((t_new, y_new),)
                    t_prev, y_prev = t_old, seg_x[-1]
                    for (ti, yi) in pts:
                        if check_c:
                            vc = hc(yi, ti, j)
                            if vc != vc:           # NaN: neither in C nor out of it; never flow on
                                raise _NanGuard("flow_set", ti, yi)
                            c_cross = vc > 0.0
                        else:
                            c_cross = False
                        d_cross = False
                        te = None
                        if check_d:
                            vd = hd(yi, ti, j)
                            if vd != vd:
                                raise _NanGuard("jump_set", ti, yi)
                            vd_at_prev, vd_prev = vd_prev, vd
                            if d_outside:
                                if vd <= 0.0:
                                    if self.priority == "jump" or self._coin():
                                        d_cross = True
                                    else:
                                        d_outside = False
                                elif graze:
                                    vd = float(vd)
                                    if gb is not None and ga[1] > gb[1] <= vd \
                                            and gb[1] <= max(ga[1] - gb[1], vd - gb[1]):
                                        te = self._graze(hd, ga, gb, (ti, vd, ev), ev, j)
                                        if te is not None and not (self.priority == "jump" or self._coin()):
                                            te = None
                                    ga, gb = (ga, (ti, vd, ev)) if gb is None else (gb, (ti, vd, ev))
                            elif vd > 0.0:
                                d_outside = True
                                if graze:
                                    ga, gb = (ti, float(vd), ev), None
                        if te is not None:
                            t_lo = seg_t[-1]
                            if te < t_lo:
                                # the touch lies in the previous step: drop that step's end sample
                                seg_t.pop(); seg_x.pop()
                                if self.keep_dense:
                                    seg_dense.pop()
                                ev_touch = gb[2] if te <= gb[0] else ev
                                return self._stop(_F_ENTER_D, te, ev_touch, seg_t, seg_x)
                            if c_cross and self._outside_c(hc, ev, te, j):
                                tc = self._locate(hc, ev, t_prev, te, j, rising=True)
                                if tc < te:
                                    return self._stop(_F_LEAVE_C, tc, ev, seg_t, seg_x)
                            return self._stop(_F_ENTER_D, te, ev, seg_t, seg_x)
                        if d_cross:
                            te = self._locate(hd, ev, t_prev, ti, j, rising=False, ga=vd_at_prev, gb=vd)
                            if c_cross and self._outside_c(hc, ev, te, j):
                                tc = self._locate(hc, ev, t_prev, te, j, rising=True)
                                if tc < te:      # left C before reaching D
                                    return self._stop(_F_LEAVE_C, tc, ev, seg_t, seg_x)
                            return self._stop(_F_ENTER_D, te, ev, seg_t, seg_x)
                        if c_cross:
                            te = self._locate(hc, ev, t_prev, ti, j, rising=True)
                            return self._stop(_F_LEAVE_C, te, ev, seg_t, seg_x)
                        t_prev, y_prev = ti, yi
                seg_t.append(t_new); seg_x.append(y_new.copy())
                if stop is not None and self._stopped(y_new, t_new, j):
                    return (_F_END, t_new, seg_x[-1], self._stop_cause(t_new, j))
        except _NanGuard as e:
            # met at a scan sample or while locating an event after the sample t_prev (whose guards
            # were numbers); a grazing search reaches back into the previous step: end before the
            # NaN point then
            if e.t <= t_prev:
                if self.keep_dense and len(seg_dense) == len(seg_t):
                    seg_dense.pop()
                while len(seg_t) > 1 and seg_t[-1] >= e.t:
                    seg_t.pop(); seg_x.pop()
                    if self.keep_dense and seg_dense:
                        seg_dense.pop()
                t_prev, y_prev = seg_t[-1], seg_x[-1]
            return self._nan_guard(e.which, t_prev, y_prev, x0, j, e.t, e.y, seg_t, seg_x, seg_dense)
        except Exception as exc:  # noqa: BLE001
            solver_ok = False
            _explain_guard(exc, self.system, solver.t, j, solver.y)
            raise
        finally:
            self.nfev += calls if direct else solver.nfev
            # the step size the solver would take next seeds the next flow (scipy's initial-step
            # estimate costs two flow-map calls and is often far off right after a jump)
            hn = getattr(solver, "h_abs", None)
            ok = solver_ok and self.reuse_step and hn is not None and math.isfinite(hn) and hn > 0
            self._next_h = hn if ok else None

    def _graze(self, h, a, b, c, ev, j):
        """A D-guard minimum bracketed by samples a > b <= c (each (t, value, evaluator)).

        Returns the time the flow touches D (the first root, or the minimum if it reaches D only
        to within tolerance), or None.
        """
        t_mid = b[0]
        ev_left, ev_right = b[2], c[2]      # the evaluator of a sample covers the interval ending there

        def gfun(s):
            e = ev_left if s <= t_mid else ev_right
            return _guard_number(h, e(s), s, j, "jump_set")

        lo, hi = a[0], c[0]
        if not hi > lo:
            return None
        # over the time since lo, not t itself: the bounded search's tolerance grows with |x|
        # (sqrt(eps) |x|), which at t = 1e5 s was 1.5 ms and lost thin sets a shift of t would keep
        res = minimize_scalar(lambda u: gfun(lo + u), bounds=(0.0, hi - lo), method="bounded",
                              options={"xatol": max(4 * _EPS * max(abs(lo), abs(hi)), 1e-10 * (hi - lo))})
        tm = min(max(lo + float(res.x), lo), hi)
        vm = gfun(tm)
        if b[1] < vm:
            tm, vm = t_mid, b[1]
        if vm < 0.0:
            te = brentq(gfun, lo, tm, xtol=4 * _EPS * max(1.0, abs(tm)), rtol=4 * _EPS)
            if gfun(te) > 0.0:
                te = min(tm, np.nextafter(te, tm))
            return te
        if vm <= self.tol:
            return tm
        return None

    def _outside_c(self, hc, ev, t, j):
        """Whether the flow at ``t`` (where it reaches D) is outside C by more than the tolerance."""
        return _guard_number(hc, ev(t), t, j, "flow_set") > self.tol

    def _locate(self, h, ev, ta, tb, j, rising, ga=None, gb=None):
        """Time in (ta, tb] where guard ``h`` along ``ev`` crosses 0 (rising: from <= 0 to > 0).

        ``ga``, ``gb``: the guard at ``ta`` and ``tb`` where the scan has evaluated it already."""

        which = "flow_set" if rising else "jump_set"

        def gfun(s):
            return _guard_number(h, ev(s), s, j, which)
        ga = gfun(ta) if ga is None else float(ga)
        if (rising and ga >= 0.0) or (not rising and ga <= 0.0):
            # Only at a flow's start, which sits on the boundary (within tolerance): does the
            # flow cross at once, or move inside first and cross later in this interval?
            # Probe toward ta by halving: the first inside point brackets the later crossing.
            hi, found = tb, False
            for _ in range(64):
                tn = ta + (hi - ta) * 0.5
                if tn <= ta:
                    break
                gn = gfun(tn)
                if (rising and gn <= 0.0) or (not rising and gn > 0.0):
                    ta, ga, tb, found = tn, gn, hi, True
                    break
                hi = tn
            if not found:
                return ta          # it crosses at once
            gb = None
        gb = gfun(tb) if gb is None else float(gb)
        if gb == 0.0:
            return tb
        return _illinois(gfun, ta, tb, ga, gb, 2 * math.ulp(max(abs(ta), abs(tb))), crossed=rising, tol=self.tol,
                         dekker=self.dekker)

    def _stop(self, outcome, te, ev, seg_t, seg_x):
        xe = np.asarray(ev(te), dtype=float)
        if te != seg_t[-1]:
            seg_t.append(te); seg_x.append(xe)
        else:
            xe = seg_x[-1]
        return outcome, te, xe, None


#: Every attribute a scipy RK23/RK45/DOP853 instance holds (as of scipy 1.17): :func:`_restart` resets
#: the ones a step reads and writes. A solver with any other attribute when a flow starts (a scipy
#: release that keeps more state, made at construction or by a step) is not restarted: the run
#: builds one for that flow, as before.
_RK_STATE = frozenset(("K", "K_extended", "_fun", "atol", "direction", "error_exponent", "f", "fun", "fun_single",
                       "fun_vectorized", "h_abs", "h_previous", "max_step", "n", "nfev", "njev", "nlu", "rtol",
                       "status", "t", "t_bound", "t_old", "vectorized", "y", "y_old"))


def _pair_rate_of(first, mid, last):
    """The paired Zeno rule's per-pair rate from a window's first, middle and last flow lengths
    (``2 _PAIR_SPAN`` flows apart end to end), or None unless it shrinks by at least 0.999 a flow at
    one geometric rate in both halves (:func:`_steady_trend`). Shared with ``hybrid.ensemble``."""
    if not (first > 0 and mid > 0):
        return None
    rho = (last / first) ** (1.0 / _PAIR_SPAN)
    return rho if rho <= 0.999 ** 2 and _steady_trend(mid / first, last / mid) else None


def _steady_trend(q1, q2):
    """Whether two halves of a window of flows shrank by ``q1`` and ``q2`` (each < 1) at one geometric
    rate: their logarithms within a factor 2 of each other. The paired Zeno rule asks it, so that a
    slow run of pairs that ends in a few much shorter flows (a contact that settles by its own rule,
    as the ferry's last bounces at the quay do) is not read as a fast accumulation."""
    if not (0.0 < q1 < 1.0 and 0.0 < q2 < 1.0):
        return False
    k = math.log(q2) / math.log(q1)
    return 0.5 <= k <= 2.0


def _restart(solver, fun, t0, x0, h_abs):
    """Set a scipy explicit Runge-Kutta ``solver`` (RK23, RK45, DOP853; not vectorized) of this run
    to start a new flow at ``(t0, x0)`` with first step ``h_abs``, as a new one built with the run's
    options and ``first_step=h_abs`` would (``h_abs`` valid: positive, at most ``t_end - t0``).

    Building one costs ~35 us of argument checks per flow (many flows between jumps are one or two
    steps long); the options, ``t_end``, the direction and the stage arrays stay the run's. A step
    of these solvers reads ``status, t, y, f, h_abs`` and sets ``t_old, y_old, h_previous`` (None
    until then, as in a new solver); tests/hybrid/test_solver.py checks that a restarted solver
    steps bit for bit as a new one.
    """
    solver.fun = fun
    solver.t, solver.y = t0, x0
    solver.t_old = solver.y_old = solver.h_previous = None
    solver.status = "running"
    solver.f = fun(t0, x0)
    solver.h_abs = h_abs


def _finite(v):
    """Every entry of the float vector ``v`` is finite: its sum of squares is finite (a NaN or inf
    makes it NaN or inf), else the exact test (squares of huge finite entries overflow). ``v.dot``
    costs half of ``v @ v`` per call (the hot path checks every flow-map input and output)."""
    return math.isfinite(v.dot(v)) or bool(np.isfinite(v).all())


#: The values of ``solve(event_locate=...)``.
_LOCATORS = ("illinois", "dekker")


def _illinois(g, a, b, ga, gb, xtol, crossed=True, tol=math.inf, dekker=False):
    """The crossing of ``g`` in ``(a, b]``: the Illinois variant of regula falsi on a bracket.

    ``g(a)`` is on the side the flow comes from, ``g(b)`` on the other (or zero). Returns a
    point within ``xtol`` of the crossing: with ``crossed`` one on ``b``'s side (the state
    there has crossed), otherwise the candidate with the smallest ``|g|`` among those on
    ``b``'s side and those on ``a``'s side within ``tol`` of zero (a guard that jumps across
    zero, e.g. where the flow map steps in t, is located on ``b``'s side: the point on the other
    side of the step is not in the set by the membership tolerance). Superlinear on
    smooth guards; about as many evaluations as Brent's method to this tolerance (~24 per
    event on the bouncing ball) but without scipy's per-call wrapper, and unbiased where
    ``brentq`` plus a one-sided nudge biased every event by an ulp of t. A bisection step
    whenever the secant leaves the bracket.

    ``dekker`` (``solve(event_locate="dekker")``): no trial point closer than ``xtol`` to an end
    of the bracket (Dekker's rule, as in Brent's method), so that once the secant has converged
    on one end the next point straddles the crossing and closes the bracket, and the end that
    stays twice is scaled by ``1 - g(c)/g(replaced end)`` (Anderson-Bjorck; 0.5 where that is
    not positive): the scalar form of ``hybrid.ensemble._illinois``.
    """
    side = 0
    b_pos = gb > 0.0
    for _ in range(300):
        w = b - a
        if w <= xtol:
            break
        if dekker:
            c = b - gb * w / (gb - ga) if gb != ga else math.nan
            if w > 2.0 * xtol and math.isfinite(c):
                lo, hi = a + xtol, b - xtol
                c = lo if c < lo else (hi if c > hi else c)
            else:
                c = a + 0.5 * w
        else:
            c = b - gb * w / (gb - ga) if gb != ga else a + 0.5 * w
            if not (a < c < b):
                c = a + 0.5 * w
        gc = g(c)
        if gc == 0.0:
            return c
        # the end that stays a second time is scaled: by 0.5 (Illinois), or by 1 - g(c)/g(replaced
        # end) where that is positive (Anderson-Bjorck, with dekker)
        if (gc > 0.0) == b_pos:       # c is on b's side
            if side == -1:
                m = 1.0 - gc / gb if dekker else 0.5
                ga *= m if m > 0.0 else 0.5
            b, gb = c, gc
            side = -1
        else:
            if side == 1:
                m = 1.0 - gc / ga if dekker else 0.5
                gb *= m if m > 0.0 else 0.5
            a, ga = c, gc
            side = 1
    # one last secant point inside the final bracket; unless the crossed side is required, return
    # the candidate nearest the root (a one-sided choice biases every jump by an ulp of t, which
    # accumulates over thousands of jumps)
    best, gbest = b, abs(gb)
    if b > a and gb != ga:
        c = b - gb * (b - a) / (gb - ga)
        if a < c < b:
            gc = g(c)
            if gc == 0.0:
                return c
            if (gc > 0.0) == b_pos or (not crossed and abs(gc) <= tol):
                if abs(gc) < gbest or (gc > 0.0) == b_pos and best is b and abs(gc) <= gbest:
                    best, gbest = c, abs(gc)
    if not crossed and abs(ga) < gbest and abs(ga) <= tol:
        best = a
    return best


def _explain_guard(exc, system, t, j, x):
    """If a guard returns something that is not a real number, say which one (as a TypeError)."""
    if not isinstance(exc, (TypeError, ValueError)) or getattr(exc, "_hybrid_checked", False):
        return
    for which, S in (("flow_set", system.flow_set), ("jump_set", system.jump_set)):
        for atom in S.atoms():
            try:
                v = atom.guard()(x, t, j)
            except Exception:  # noqa: BLE001
                continue
            if not _real(v):
                raise TypeError(f"the guard {atom.name!r} of {which} must return a real number; at t={float(t)!r}, "
                                f"j={j}, x={np.asarray(x).tolist()} it returned {type(v).__name__} {v!r:.80}") from exc
