"""Property-based tests over random hybrid systems and initial states."""

import numpy as np
from hypothesis import given, settings, strategies as st

import hybrid
from hybrid import HybridSystem, TerminationCause
from hybrid.sets import Sublevel
from hybrid.testing import check_solution

finite = st.floats(-2.0, 2.0, allow_nan=False)


@st.composite
def linear_guard(draw):
    a = np.array([draw(finite), draw(finite)])
    if np.linalg.norm(a) < 0.1:
        a = np.array([1.0, 0.0])
    c = draw(finite)
    return a, c


@st.composite
def random_system(draw):
    """x' = A x + b, C = {a1.x <= c1} (| or &) {a2.x <= c2}, D = closure of the complement of C,
    g = contraction toward a point inside C."""
    A = np.array([[draw(finite), draw(finite)], [draw(finite), draw(finite)]])
    b = np.array([draw(finite), draw(finite)])
    (a1, c1), (a2, c2) = draw(linear_guard()), draw(linear_guard())
    combine = draw(st.sampled_from(["and", "or"]))
    s1 = Sublevel(lambda x, a1=a1, c1=c1: a1 @ x - c1)
    s2 = Sublevel(lambda x, a2=a2, c2=c2: a2 @ x - c2)
    C = (s1 & s2) if combine == "and" else (s1 | s2)
    D = ~C
    rho = draw(st.floats(0.0, 0.9))
    H = HybridSystem(lambda x: A @ x + b, lambda x: rho * x, flow_set=C, jump_set=D)
    return H


@settings(max_examples=60, deadline=None)
@given(H=random_system(), x0=st.tuples(finite, finite), priority=st.sampled_from(["jump", "flow"]))
def test_oracles_hold_on_random_systems(H, x0, priority):
    sol = hybrid.solve(H, np.array(x0), (0.0, 3.0), j_max=30, priority=priority, rtol=1e-8, atol=1e-10,
                       zeno_jumps=10)
    check_solution(sol, H, priority=priority, tol=1e-5)
    assert sol.termination in (TerminationCause.T_END, TerminationCause.J_END, TerminationCause.ZENO,
                               TerminationCause.NOT_IN_C_OR_D, TerminationCause.BLOWUP)
    if sol.termination is TerminationCause.T_END:
        assert sol.t_final == 3.0
    if sol.termination is TerminationCause.J_END:
        assert sol.jump_count == 30
    if sol.termination is TerminationCause.NOT_IN_C_OR_D:
        # C ∪ D is the whole plane here, so the only way out is g mapping outside both: impossible
        raise AssertionError(f"C ∪ D covers the plane, yet: {sol.message}")


@settings(max_examples=40, deadline=None)
@given(x0=st.floats(0.0, 0.99), rate=st.floats(0.1, 5.0), lo=st.floats(1.0, 2.0))
def test_priority_is_respected_in_overlap(x0, rate, lo):
    # x' = rate on C = {x <= lo + 1}, D = {x >= lo}: overlap [lo, lo + 1]
    H = HybridSystem(lambda x: np.array([rate]), lambda x: np.array([0.0]),
                     flow_set=Sublevel(lambda x: x[0] - (lo + 1.0)), jump_set=Sublevel(lambda x: lo - x[0]))
    jp = hybrid.solve(H, [x0], (0.0, 10.0), j_max=1, priority="jump")
    fl = hybrid.solve(H, [x0], (0.0, 10.0), j_max=1, priority="flow")
    if jp.jump_count:
        assert abs(jp.pre_jump_states[0, 0] - lo) < 1e-9            # jumps on entering D
    if fl.jump_count:
        assert abs(fl.pre_jump_states[0, 0] - (lo + 1.0)) < 1e-9    # jumps only when leaving C


@settings(max_examples=100, deadline=None)
@given(p=st.tuples(finite, finite), g1=linear_guard(), g2=linear_guard(), g3=linear_guard())
def test_set_algebra_matches_boolean_logic(p, g1, g2, g3):
    x = np.array(p)
    atoms = [Sublevel(lambda x, a=a, c=c: a @ x - c) for a, c in (g1, g2, g3)]
    vals = [float(a.value(x)) for a in atoms]
    if min(abs(v) for v in vals) < 1e-9:
        return                                        # on a boundary: closures disagree by design
    inside = [v <= 0 for v in vals]
    A, B, Cs = atoms
    assert (A & B).contains(x, tol=0) == (inside[0] and inside[1])
    assert (A | B).contains(x, tol=0) == (inside[0] or inside[1])
    assert (~A).contains(x, tol=0) == (not inside[0])
    assert (~(A & B) | Cs).contains(x, tol=0) == ((not (inside[0] and inside[1])) or inside[2])
    # De Morgan on guards
    assert (~(A & B)).value(x) == (~A | ~B).value(x)
