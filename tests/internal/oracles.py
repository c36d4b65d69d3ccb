"""Shared helpers for the test suite: solve-and-check in one call."""

import hybrid
from hybrid.testing import check_solution


def solve_checked(system, x0, t_span, j_max=10**6, priority="jump", **kw):
    """Solve and run every hybrid.testing oracle on the result; return the solution."""
    sol = hybrid.solve(system, x0, t_span, j_max, priority=priority, **kw)
    check_solution(sol, system, priority=priority)
    return sol
