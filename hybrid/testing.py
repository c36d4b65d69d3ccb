"""Oracles that check a solution against its hybrid system.

Call :func:`check_solution` on any :class:`~hybrid.HybridSolution` (ours or your
own) to assert the defining properties of a solution of ``H = (C, f, D, g)``:

* the samples lie on a hybrid time domain: ``t`` and ``j`` never decrease and
  between two consecutive samples exactly one of them advances, ``j`` by one;
* every flow sample lies in C, and the flow satisfies ``x' = f(x)``;
* every jump starts in D and lands on ``g(x)``;
* with jump priority, no flow passes through the interior of D.

Each check raises :class:`AssertionError` with the first offending sample.
"""

from __future__ import annotations

import numpy as np

from .sets import DEFAULT_TOL

__all__ = ["check_solution", "check_time_domain", "check_flows_in_flow_set", "check_flow_map",
           "check_jumps", "check_jump_priority"]


def check_time_domain(sol):
    """t and j never decrease; between samples exactly one advances, j by exactly 1."""
    t, j = np.asarray(sol.t), np.asarray(sol.j)
    dt, dj = np.diff(t), np.diff(j)
    bad = np.nonzero(dt < 0)[0]
    if bad.size:
        k = bad[0]
        raise AssertionError(f"t decreases between samples {k} and {k + 1}: {t[k]!r} -> {t[k + 1]!r}")
    bad = np.nonzero((dj != 0) & (dj != 1))[0]
    if bad.size:
        k = bad[0]
        raise AssertionError(f"j changes by {dj[k]} between samples {k} and {k + 1} (must be 0 or 1)")
    bad = np.nonzero((dt > 0) == (dj > 0))[0]
    if bad.size:
        k = bad[0]
        what = "both t and j advance" if dj[k] else "neither t nor j advances"
        raise AssertionError(f"{what} between samples {k} and {k + 1} at t={t[k]!r}, j={j[k]}")



def check_flows_in_flow_set(sol, system, tol=1e-6):
    """Every sample of a flow of positive length lies in C (guard <= tol).

    The default ``tol`` is looser than the solver's membership tolerance: a
    located event lies on the boundary only to the accuracy of root finding
    and of the ODE solution there.
    """
    h = system.flow_set.guard()
    for seg in sol.segments:
        if seg.t.size < 2:
            continue
        for tk, xk in zip(seg.t, seg.x):
            v = float(h(xk, tk, seg.j))
            if v > tol:
                raise AssertionError(f"flow sample outside C at t={tk!r}, j={seg.j}: x={xk.tolist()}, "
                                     f"C guard {v:.3g} > {tol:g}")


def check_flow_map(sol, system, rtol=1e-4, atol=1e-6):
    """Each flow segment's dense output has derivative f(x): checked by central differences.

    Needs ``dense_output=True``; segments without an interpolant are skipped.
    """
    for seg in sol.segments:
        if seg.dense is None or seg.length <= 1e-8 * max(1.0, abs(seg.t_end)):
            continue                     # too short for a finite-difference derivative
        ts = seg.t[0] + seg.length * np.array([0.25, 0.5, 0.75])
        for tk in ts:
            hstep = max(1e-6 * seg.length, 1e-7 * max(1.0, abs(tk)))
            lo, hi = max(seg.t[0], tk - hstep), min(seg.t[-1], tk + hstep)
            if hi <= lo:
                continue
            deriv = (seg.dense(hi) - seg.dense(lo)) / (hi - lo)
            fx = system.flow(seg.dense(tk), tk, seg.j)
            if not np.allclose(deriv, fx, rtol=rtol, atol=atol * max(1.0, float(np.max(np.abs(fx))))):
                raise AssertionError(f"flow does not satisfy x' = f(x) at t={tk!r}, j={seg.j}: "
                                     f"dx/dt={deriv.tolist()}, f(x)={fx.tolist()}")


def check_jumps(sol, system, tol=1e-6, rtol=1e-12, atol=1e-12):
    """Every jump starts in D (guard <= tol) and lands on g(x) (to rtol/atol)."""
    hd = system.jump_set.guard()
    for k in sol.jump_indices:
        t, j = float(sol.t[k - 1]), int(sol.j[k - 1])
        xm, xp = sol.x[k - 1], sol.x[k]
        v = float(hd(xm, t, j))
        if v > tol:
            raise AssertionError(f"jump from outside D at t={t!r}, j={j}: x={xm.tolist()}, D guard {v:.3g} > {tol:g}")
        gx = system.jump(xm, t, j)
        if not np.allclose(xp, gx, rtol=rtol, atol=atol):
            raise AssertionError(f"jump at t={t!r}, j={j} lands on {xp.tolist()}, but g(x) = {gx.tolist()}")


def check_jump_priority(sol, system, tol=DEFAULT_TOL):
    """With jump priority, no flow sample after a flow's first lies strictly inside D (guard < -tol)."""
    hd = system.jump_set.guard()
    for seg in sol.segments:
        for tk, xk in zip(seg.t[1:], seg.x[1:]):
            v = float(hd(xk, tk, seg.j))
            if v < -tol:
                raise AssertionError(f"flow passes through the interior of D at t={tk!r}, j={seg.j}: "
                                     f"x={xk.tolist()}, D guard {v:.3g}")


def check_solution(sol, system, *, priority="jump", tol=1e-6, flow_map=True):
    """Run every oracle that applies; raise AssertionError at the first violation."""
    check_time_domain(sol)
    check_flows_in_flow_set(sol, system, tol=tol)
    check_jumps(sol, system, tol=tol)
    if flow_map:
        check_flow_map(sol, system)
    if priority == "jump":
        check_jump_priority(sol, system, tol=tol)
