"""A jump guard that steps across zero (a flow map or guard switched by a clock *state*).

The located jump state must be in D by the membership tolerance: where the guard jumps from
+0.1 to -1 at the step, the point on the outside (|g| = 0.1, the smaller) is not in D, and a jump
map that does nothing there made an endless burst of no-op jumps (ZENO). This is what the docking
plant did at a step wind onset (the wind reads the plant's clock state, an ulp away from the
solver's t). Regression test for that burst.
"""

import numpy as np

import hybrid
from hybrid.sets import Sublevel

T_STEP = 1.7          # s: the step of the guard, in the clock state tau


def _system():
    # x = (tau, flag): tau' = 1 is a clock state; D = {guard <= 0}, where the guard steps from
    # +0.1 to -1 when tau reaches T_STEP (until the flag is set); the jump sets the flag only if
    # tau has reached T_STEP (as the quay's jump map acts only on a transition that is due)
    def f(x):
        return np.array([1.0, 0.0])

    def guard(x):
        if x[1] > 0.5:
            return 1.0
        return -1.0 if x[0] >= T_STEP else 0.1

    def g(x):
        return np.array([x[0], 1.0 if x[0] >= T_STEP else x[1]])

    return hybrid.HybridSystem(f, g, jump_set=Sublevel(guard, name="step"), state_names=("tau", "flag"))


def test_a_guard_that_steps_across_zero_jumps_once_inside_d():
    sol = hybrid.solve(_system(), [0.0, 0.0], (0.0, 3.0), j_max=100)
    assert str(sol.termination) == "T_END"
    assert sol.jump_count == 1
    (i,) = sol.jump_indices
    # the jump is taken from inside D: the clock has reached the step, the flag is set by the jump
    assert sol.x[i][0] >= T_STEP
    assert sol.x[i + 1][1] == 1.0
    assert abs(sol.jump_times[0] - T_STEP) < 1e-12


def test_same_from_a_continued_solution():
    H = _system()
    a = hybrid.solve(H, [0.0, 0.0], (0.0, T_STEP - 0.25), j_max=100)
    b = hybrid.solve(H, a, 3.0)
    assert str(b.termination) == "T_END" and b.jump_count == 1


def test_the_ensemble_takes_the_jump_inside_d_too():
    # the same system, vectorised, for three members with steps at different clock values
    steps = np.array([1.7, 0.9, 2.3])

    def F(X, t, j, p):
        return np.column_stack([np.ones(len(X)), np.zeros(len(X))])

    def guard(X, t, j, p):
        on = X[:, 0] >= p[:, 0]
        return np.where(X[:, 1] > 0.5, 1.0, np.where(on, -1.0, 0.1))

    def G(X, t, j, p):
        return np.column_stack([X[:, 0], np.where(X[:, 0] >= p[:, 0], 1.0, X[:, 1])])

    sys_ = hybrid.VectorizedSystem(F, G, guard, state_names=("tau", "flag"))
    sols = hybrid.solve_ensemble(sys_, np.zeros((3, 2)), (0.0, 3.0), 100, p=steps[:, None])
    for T, sol in zip(steps, sols):
        assert str(sol.termination) == "T_END" and sol.jump_count == 1
        (i,) = sol.jump_indices
        assert sol.x[i][0] >= T and sol.x[i + 1][1] == 1.0
