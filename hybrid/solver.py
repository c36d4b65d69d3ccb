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

Semantics
---------
Membership
    ``x`` is in a set when its guard is ``<= set_tol``.
Priority in C ∩ D
    ``"jump"`` (default): jump. ``"flow"``: flow, and jump only when the flow
    leaves C. ``"random"``: a fair coin from ``rng`` at each decision point and
    each time a flow enters D.
Events
    A flow stops when its C guard turns positive (leaves C) or, with jump
    priority, when its D guard turns ``<= 0`` from positive (enters D). The
    instant is located with Brent's method on the step's dense output to
    ``4 eps`` in time. A jump happens because the event fired, even if the
    located state sits 1e-15 on the wrong side of the boundary.
Half-open triggering
    After a jump the new state re-enters D at once only if it is inside D by
    more than ``set_tol``, or if the jump itself moved it onto D's boundary
    (so ``D = {1} ∪ {2}`` works). A guard that was zero before the jump and is
    still zero after it (the boundary the event was located on) does not fire
    again unless the flow really crosses it.
Missed crossings
    Each accepted step's dense output is sampled at ``event_scan`` interior
    points (default 4) besides its end, so two crossings inside one step are
    found unless they lie closer than about a fifth of the step. For a
    guarantee, bound the step with ``max_step``.
Zeno and chattering
    ``zeno_jumps`` consecutive jumps spanning at most ``zeno_time`` of flow end
    the run with :attr:`TerminationCause.ZENO`, with time and state in the
    message. Zero-length flows count, so floating-point time stalls are caught.
Blow-up and failure
    A non-finite state ends the run with BLOWUP; a failing ODE solver with
    SOLVER_FAILED and scipy's message.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np
from scipy.integrate import BDF, DOP853, LSODA, RK23, RK45, OdeSolution, OdeSolver, Radau
from scipy.optimize import brentq

from .solution import FlowSegment, HybridSolution, TerminationCause
from .system import HybridSystem

__all__ = ["solve", "METHODS", "PRIORITIES"]

METHODS = {"RK23": RK23, "RK45": RK45, "DOP853": DOP853, "Radau": Radau, "BDF": BDF, "LSODA": LSODA}
PRIORITIES = ("jump", "flow", "random")

_EPS = np.finfo(float).eps

# outcome of one flow
_F_TEND, _F_LEAVE_C, _F_ENTER_D, _F_BLOWUP, _F_FAILED = range(5)


def _evaluator(sol):
    """A fast scalar-time evaluator of one step's dense output.

    scipy's RkDenseOutput builds its power vector with np.tile and cumprod on
    every call, which dominates event location; for the explicit Runge-Kutta
    interpolants (``y_old + h Q [x, x^2, ...]``) we evaluate the same
    polynomial directly. Other interpolants are called as they are.
    """
    Q = getattr(sol, "Q", None)
    if Q is None or type(sol).__name__ != "RkDenseOutput":
        return sol
    t_old, h, y_old = sol.t_old, sol.h, sol.y_old
    n, order = Q.shape
    if n * order <= 48:
        # small systems: plain floats beat numpy's per-call overhead
        rows, y0 = Q.tolist(), y_old.tolist()
        rng = range(order - 1, -1, -1)

        def ev(t):
            x = (t - t_old) / h
            out = []
            for row, yk in zip(rows, y0):
                acc = 0.0
                for i in rng:
                    acc = (acc + row[i]) * x
                out.append(yk + h * acc)
            return np.array(out)
        return ev

    def ev(t):
        x = (t - t_old) / h
        p = np.empty(order)
        acc = 1.0
        for k in range(order):
            acc *= x
            p[k] = acc
        return y_old + h * (Q @ p)
    return ev


def _check_options(system, x0, t_span, j_max, priority, method, rtol, atol, max_step, first_step,
                   event_scan, set_tol, zeno_jumps, zeno_time):
    if not isinstance(system, HybridSystem):
        raise TypeError(f"system must be a hybrid.HybridSystem, got {type(system).__name__}")
    x0 = system.check_state(x0)
    try:
        t0, tf = (float(v) for v in t_span)
    except (TypeError, ValueError):
        raise ValueError(f"t_span must be a pair (t0, t_end) of numbers, got {t_span!r}") from None
    if not math.isfinite(t0) or math.isnan(tf):
        raise ValueError(f"t_span must start at a finite time, got {t_span!r}")
    if tf < t0:
        raise ValueError(f"t_span must have t_end >= t0, got {t_span!r}")
    if isinstance(j_max, bool) or not (j_max == math.inf or (float(j_max) == int(j_max) and j_max >= 0)):
        raise ValueError(f"j_max must be a non-negative integer or inf, got {j_max!r}")
    if priority not in PRIORITIES:
        raise ValueError(f"priority must be one of {', '.join(PRIORITIES)}, got {priority!r}")
    if isinstance(method, str):
        if method not in METHODS:
            raise ValueError(f"method must be one of {', '.join(METHODS)} or an OdeSolver subclass, got {method!r}")
        method = METHODS[method]
    elif not (isinstance(method, type) and issubclass(method, OdeSolver)):
        raise ValueError(f"method must be one of {', '.join(METHODS)} or an OdeSolver subclass, got {method!r}")
    for name, v in (("rtol", rtol), ("set_tol", set_tol)):
        if not (np.isscalar(v) and v > 0):
            raise ValueError(f"{name} must be a positive number, got {v!r}")
    if np.any(np.asarray(atol) <= 0):
        raise ValueError(f"atol must be positive, got {atol!r}")
    if not max_step > 0:
        raise ValueError(f"max_step must be positive, got {max_step!r}")
    if first_step is not None and not first_step > 0:
        raise ValueError(f"first_step must be positive or None, got {first_step!r}")
    if int(event_scan) != event_scan or event_scan < 0:
        raise ValueError(f"event_scan must be a non-negative integer, got {event_scan!r}")
    if int(zeno_jumps) != zeno_jumps or zeno_jumps < 2:
        raise ValueError(f"zeno_jumps must be an integer >= 2, got {zeno_jumps!r}")
    if zeno_time is not None and not zeno_time >= 0:
        raise ValueError(f"zeno_time must be >= 0 or None, got {zeno_time!r}")
    return x0, t0, tf, method


def solve(system, x0, t_span, j_max=10**6, *, priority="jump", method="RK45", rtol=1e-6, atol=1e-9,
          max_step=np.inf, first_step=None, event_scan=4, set_tol=1e-9, zeno_jumps=50, zeno_time=None,
          rng=None, dense_output=True, solver_options=None):
    """Solve a hybrid system from ``x0`` on ``t_span`` with at most ``j_max`` jumps.

    Parameters
    ----------
    system : HybridSystem
    x0 : array_like, shape (n,)
    t_span : (float, float)
        ``(t0, t_end)``; ``t_end`` may be ``inf`` if ``j_max`` is finite.
    j_max : int or inf
        Stop after this many jumps (J_END).
    priority : {"jump", "flow", "random"}
        What to do in C ∩ D.
    method : str or OdeSolver subclass
        ODE solver, as in :func:`scipy.integrate.solve_ivp`.
    rtol, atol : float or array_like
        Solver tolerances.
    max_step : float
        Largest step the ODE solver may take.
    first_step : float, optional
        First step of every flow (default: scipy's estimate).
    event_scan : int
        Interior points of each step at which guards are sampled in addition
        to the step's end (0: step ends only).
    set_tol : float
        Absolute tolerance on guard values for membership in C and D.
    zeno_jumps : int
        Number of consecutive jumps that, spanning at most ``zeno_time`` of
        flow, end the run with ZENO.
    zeno_time : float, optional
        Default ``1e-10 * max(1, t_end - t0)`` (``1e-10 * max(1, |t|)`` when
        ``t_end`` is infinite).
    rng : int or numpy.random.Generator, optional
        Seed or generator for ``priority="random"``.
    dense_output : bool
        Keep each flow's continuous interpolant in ``solution.segments``.
    solver_options : dict, optional
        Extra keyword arguments for the OdeSolver (e.g. ``jac`` for Radau/BDF).

    Returns
    -------
    HybridSolution
    """
    x0, t0, tf, method_cls = _check_options(system, x0, t_span, j_max, priority, method, rtol, atol,
                                            max_step, first_step, event_scan, set_tol, zeno_jumps,
                                            zeno_time)
    run = _Run(system, method_cls, t0, tf, j_max, priority, rtol, atol, max_step, first_step,
               int(event_scan), set_tol, int(zeno_jumps), zeno_time, rng, dense_output,
               dict(solver_options or {}))
    return run.execute(x0)


class _Run:
    """State of one call to :func:`solve` (kept off the public API)."""

    def __init__(self, system, method_cls, t0, tf, j_max, priority, rtol, atol, max_step, first_step,
                 event_scan, set_tol, zeno_jumps, zeno_time, rng, dense_output, solver_options):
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
        self.priority = priority
        self.rtol, self.atol = rtol, atol
        self.max_step, self.first_step = max_step, first_step
        self.scan = (np.arange(1, event_scan + 1) / (event_scan + 1)) if event_scan else None
        self.tol = set_tol
        self.zeno_jumps = zeno_jumps
        if zeno_time is None:
            self.zeno_time = 1e-10 * max(1.0, tf - t0) if math.isfinite(tf) else None
        else:
            self.zeno_time = float(zeno_time)
        self.rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        self.dense = dense_output or event_scan > 0
        self.keep_dense = dense_output
        self.solver_options = solver_options
        self.nfev = 0
        self.nsteps = 0
        self.reuse_step = True
        self._next_h = None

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

    # -- main loop ---------------------------------------------------------------
    def execute(self, x0):
        t, j, x = self.t0, 0, x0
        seg_t, seg_x, seg_dense = [t], [x], []
        T, J, X = [], [], []          # finished segments' samples
        segments = []
        recent = deque(maxlen=self.zeno_jumps)   # times of the latest jumps
        checked_g_shape = False
        n = x0.size

        try:
            fx = np.asarray(self.f(x0, t, 0), dtype=float)
        except Exception as exc:  # noqa: BLE001 - re-raise with context
            raise type(exc)(f"flow_map failed at x0={x0}: {exc}") from exc
        if fx.shape != x0.shape:
            raise ValueError(f"flow_map returned shape {fx.shape} at x0, expected {x0.shape}")

        # the state's membership at the current decision point
        gc = self._gc(x, t, j)
        gd = self._gd(x, t, j)
        in_c = gc <= self.tol
        in_d = gd <= self.tol
        d_outside_start = not in_d    # for the first flow's D-entry detection
        cause, message = None, ""

        while True:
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
                outcome, t_new, x_new, info = self._flow(t, x, j, seg_t, seg_x, seg_dense, d_outside_start)
                if outcome == _F_BLOWUP:
                    cause = TerminationCause.BLOWUP
                    message = f"the state became non-finite after t={t_new:.17g}, j={j}; last finite x={x_new.tolist()}"
                    break
                if outcome == _F_FAILED:
                    cause = TerminationCause.SOLVER_FAILED
                    message = f"ODE solver failed at t={t_new:.17g}, j={j}: {info}"
                    t, x = t_new, x_new
                    break
                t, x = t_new, x_new
                if outcome == _F_TEND:
                    cause, message = TerminationCause.T_END, f"reached t_end={self.tf:g}"
                    break
                if outcome == _F_ENTER_D:
                    in_c, in_d = True, True
                    gc, gd = self._gc(x, t, j), self._gd(x, t, j)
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
            x_minus = x
            try:
                x_plus = np.asarray(self.g(x, t, j), dtype=float)
            except Exception as exc:  # noqa: BLE001
                raise type(exc)(f"jump_map failed at t={t}, j={j}, x={x.tolist()}: {exc}") from exc
            if not checked_g_shape:
                if x_plus.shape != (n,):
                    raise ValueError(f"jump_map returned shape {x_plus.shape}, expected {(n,)}")
                checked_g_shape = True
            if x_plus is x_minus:
                x_plus = x_plus.copy()
            # close the segment j
            segments.append(self._segment(j, seg_t, seg_x, seg_dense))
            T.extend(seg_t); J.extend([j] * len(seg_t)); X.extend(seg_x)
            j += 1
            x = x_plus
            seg_t, seg_x, seg_dense = [t], [x], []
            if not np.all(np.isfinite(x)):
                cause = TerminationCause.BLOWUP
                message = f"the jump map returned a non-finite state at t={t:.17g}, j={j}: {x.tolist()}"
                break
            recent.append(t)
            if j >= self.j_max:
                cause, message = TerminationCause.J_END, f"reached j_max={self.j_max}"
                break
            if len(recent) == self.zeno_jumps:
                ztime = self.zeno_time if self.zeno_time is not None else 1e-10 * max(1.0, abs(t))
                if recent[-1] - recent[0] <= ztime:
                    cause = TerminationCause.ZENO
                    message = (f"Zeno or chattering: {self.zeno_jumps} jumps within {recent[-1] - recent[0]:.3g} "
                               f"of flow (zeno_time {ztime:.3g}), at t={t:.17g}, j={j}, x={x.tolist()}")
                    break
            gc = self._gc(x, t, j)
            gd = self._gd(x, t, j)
            in_c = gc <= self.tol
            in_d = gd < -self.tol or (gd <= self.tol and self._arrived_in_d(x_minus, x, t, j))
            d_outside_start = not in_d

        segments.append(self._segment(j, seg_t, seg_x, seg_dense))
        T.extend(seg_t); J.extend([j] * len(seg_t)); X.extend(seg_x)
        return HybridSolution(np.array(T), np.array(J, dtype=int), np.array(X).reshape(len(T), n), cause,
                              message, segments, self.system.state_names, self.nfev, self.nsteps)

    def _segment(self, j, seg_t, seg_x, seg_dense):
        ts = np.array(seg_t)
        xs = np.array(seg_x).reshape(len(seg_t), -1)
        dense = None
        if self.keep_dense and ts.size > 1:
            dense = OdeSolution(ts, seg_dense[:ts.size - 1])
        ts.setflags(write=False)
        xs.setflags(write=False)
        return FlowSegment(j, ts, xs, dense)

    # -- one flow ----------------------------------------------------------------
    def _flow(self, t0, x0, j, seg_t, seg_x, seg_dense, d_outside_start):
        """Integrate from (t0, x0) until an event, t_end, or failure. Appends samples to seg_*."""
        f = self.f
        fun = (lambda t, y: f(y, t, j))
        check_d = self.d_const is None and self.priority != "flow"
        check_c = self.c_const is None
        hc, hd = self.hc, self.hd
        kw = dict(rtol=self.rtol, atol=self.atol, max_step=self.max_step, **self.solver_options)
        first = self.first_step if self.first_step is not None else self._next_h
        if first is not None and first > 0 and "first_step" not in self.solver_options:
            room = self.tf - t0
            if room > 0:
                kw["first_step"] = min(first, room)
        solver = self.method_cls(fun, t0, x0, self.tf, **kw)
        d_outside = d_outside_start if self.d_const is None else True
        scan = self.scan
        try:
            while True:
                if solver.status != "running":
                    return _F_TEND, solver.t, solver.y, None
                msg = solver.step()
                self.nsteps += 1
                if solver.status == "failed":
                    return _F_FAILED, solver.t, solver.y, msg
                t_old, t_new, y_new = solver.t_old, solver.t, solver.y
                if not np.all(np.isfinite(y_new)):
                    return _F_BLOWUP, t_old, seg_x[-1], None
                if not (check_c or check_d or self.keep_dense):
                    seg_t.append(t_new); seg_x.append(y_new.copy())
                    continue
                sol = solver.dense_output() if self.dense else None
                if sol is not None and self.keep_dense:
                    seg_dense.append(sol)
                if check_c or check_d:
                    if sol is None:
                        sol = solver.dense_output()
                    # sample points in this step: interior scan points, then the end
                    if scan is not None:
                        ts = (t_old + (t_new - t_old) * scan).tolist()
                        ev = _evaluator(sol)
                        if ev is sol:
                            ys = sol(np.asarray(ts))
                            pts = [(ts[k], ys[:, k]) for k in range(len(ts))]
                        else:
                            pts = [(tk, ev(tk)) for tk in ts]
                        pts.append((t_new, y_new))
                    else:
                        pts = ((t_new, y_new),)
                    t_prev = t_old
                    for (ti, yi) in pts:
                        c_cross = check_c and hc(yi, ti, j) > 0.0
                        d_cross = False
                        if check_d:
                            vd = hd(yi, ti, j)
                            if d_outside:
                                if vd <= 0.0:
                                    if self.priority == "jump" or self._coin():
                                        d_cross = True
                                    else:
                                        d_outside = False
                            elif vd > 0.0:
                                d_outside = True
                        if d_cross:
                            te = self._locate(hd, sol, t_prev, ti, j, rising=False)
                            if c_cross and hc(_evaluator(sol)(te), te, j) > self.tol:
                                tc = self._locate(hc, sol, t_prev, te, j, rising=True)
                                if tc < te:      # left C before reaching D
                                    return self._stop(_F_LEAVE_C, tc, sol, seg_t, seg_x)
                            return self._stop(_F_ENTER_D, te, sol, seg_t, seg_x)
                        if c_cross:
                            te = self._locate(hc, sol, t_prev, ti, j, rising=True)
                            return self._stop(_F_LEAVE_C, te, sol, seg_t, seg_x)
                        t_prev = ti
                seg_t.append(t_new); seg_x.append(y_new.copy())
        finally:
            self.nfev += solver.nfev
            # the step size the solver would take next seeds the next flow (scipy's initial-step
            # estimate costs two flow-map calls and is often far off right after a jump)
            h = getattr(solver, "h_abs", None)
            self._next_h = h if (self.reuse_step and h is not None and math.isfinite(h) and h > 0) else None

    def _locate(self, h, sol, ta, tb, j, rising):
        """Time in (ta, tb] where guard ``h`` along ``sol`` crosses 0 (rising: from <= 0 to > 0)."""
        ev = _evaluator(sol)

        def gfun(s):
            return float(h(ev(s), s, j))
        ga = gfun(ta)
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
        gb = gfun(tb)
        if gb == 0.0:
            # brentq needs a strict bracket; tb itself is on the boundary
            return tb
        te = brentq(gfun, ta, tb, xtol=4 * _EPS * max(1.0, abs(tb)), rtol=4 * _EPS)
        if rising:
            # make sure the returned time is at or past the crossing (guard >= 0)
            if gfun(te) < 0.0:
                te = min(tb, np.nextafter(te, tb))
        elif gfun(te) > 0.0:
            te = min(tb, np.nextafter(te, tb))
        return te

    def _stop(self, outcome, te, sol, seg_t, seg_x):
        xe = np.asarray(_evaluator(sol)(te), dtype=float)
        if te != seg_t[-1]:
            seg_t.append(te); seg_x.append(xe)
        else:
            xe = seg_x[-1]
        return outcome, te, xe, None
