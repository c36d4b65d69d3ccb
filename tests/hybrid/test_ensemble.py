"""hybrid.solve_ensemble: members in lockstep against closed forms and against hybrid.solve one by one."""

import collections
import math
import sys
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hybrid
from hybrid import TerminationCause as TC
from hybrid.examples import bouncing_ball, sampled_data
from hybrid.sets import Sublevel
from hybrid.testing import check_solution

G = bouncing_ball.GAMMA


def balls():
    """The bouncing ball (hybrid/examples/bouncing_ball.py), restitution p[:, 0] per member."""
    return hybrid.VectorizedSystem(
        flow_map=lambda X, t, j, p: np.stack([X[:, 1], np.full(len(X), -G)], axis=1),
        jump_map=lambda X, t, j, p: np.stack([np.zeros(len(X)), -p[:, 0] * X[:, 1]], axis=1),
        jump_guard=lambda X, t, j, p: np.maximum(X[:, 0], X[:, 1]),
        flow_guard=lambda X, t, j, p: -X[:, 0],
        state_names=("height", "velocity"), state_units=("m", "m/s"), time_unit="s")


def loops(a=0.5, b=1.0, k=2.0):
    """The sampled-data loop (hybrid/examples/sampled_data.py), sample period p[:, 0] per member."""
    return hybrid.VectorizedSystem(
        lambda X, t, j, p: np.stack([a * X[:, 0] + b * X[:, 1], np.zeros(len(X)), np.ones(len(X))], axis=1),
        lambda X, t, j, p: np.stack([X[:, 0], -k * X[:, 0], np.zeros(len(X))], axis=1),
        jump_guard=lambda X, t, j, p: p[:, 0] - X[:, 2],
        flow_guard=lambda X, t, j, p: X[:, 2] - p[:, 0],
        state_names=("x", "u", "tau"))


TIGHT = dict(rtol=1e-10, atol=1e-12)
LAMS = np.array([0.3, 0.5, 0.7, 0.8, 0.9])
H0S = np.array([0.5, 1.0, 1.5, 2.0, 0.8])


@pytest.fixture(scope="module")
def ball_runs():
    X0 = np.c_[H0S, np.zeros(LAMS.size)]
    ens = hybrid.solve_ensemble(balls(), X0, (0.0, 30.0), p=LAMS[:, None], **TIGHT)
    single = [hybrid.solve(bouncing_ball.system(lam=lam), [h0, 0.0], (0.0, 30.0), **TIGHT)
              for lam, h0 in zip(LAMS, H0S)]
    return ens, single


def test_balls_jump_times_match_the_closed_form(ball_runs):
    ens, _ = ball_runs
    for sol, lam, h0 in zip(ens, LAMS, H0S):
        k = np.arange(1, sol.jump_count + 1)
        exact = bouncing_ball.jump_times(k, h0=h0, lam=lam)
        assert sol.jump_count > 10
        np.testing.assert_allclose(sol.jump_times, exact, rtol=1e-9, atol=0)
        # every impact lands at height 0 with velocity lam times the impact speed
        np.testing.assert_allclose(sol.post_jump_states[:, 1], -lam * sol.pre_jump_states[:, 1], rtol=1e-12)


def test_balls_end_zeno_near_the_closed_form_zeno_time(ball_runs):
    ens, _ = ball_runs
    for sol, lam, h0 in zip(ens, LAMS, H0S):
        assert sol.termination is TC.ZENO, sol.message
        t_star = bouncing_ball.zeno_time(h0=h0, lam=lam)
        assert sol.zeno_time == pytest.approx(t_star, rel=1e-8)
        assert sol.t_final < t_star
        assert "Zeno" in sol.message and "t=" in sol.message


def test_balls_agree_with_individual_solves(ball_runs):
    ens, single = ball_runs
    for e, s in zip(ens, single):
        assert e.termination is s.termination
        assert e.jump_count == s.jump_count
        np.testing.assert_allclose(e.jump_times, s.jump_times, rtol=1e-11, atol=0)
        assert e.zeno_time == pytest.approx(s.zeno_time, rel=1e-10)
        # the same method and controller: the same steps (scipy's RK45 in hybrid.solve)
        assert abs(e.nsteps - s.nsteps) <= 2
        assert e.state_names == ("height", "velocity") and e.state_units == ("m", "m/s") and e.time_unit == "s"


def test_ball_solutions_pass_the_oracles(ball_runs):
    ens, _ = ball_runs
    for sol, lam in zip(ens, LAMS):
        assert all(seg.dense is None for seg in sol.segments)
        check_solution(sol, bouncing_ball.system(lam=lam), flow_map=False)


def test_t_end_inside_the_bounces():
    sols = hybrid.solve_ensemble(balls(), [[1.0, 0.0], [1.0, 0.0]], (0.0, 1.0), p=[[0.8], [0.5]], **TIGHT)
    for sol, lam in zip(sols, (0.8, 0.5)):
        assert sol.termination is TC.T_END and sol.t_final == 1.0
        k = np.arange(1, sol.jump_count + 1)
        np.testing.assert_allclose(sol.jump_times, bouncing_ball.jump_times(k, lam=lam), rtol=1e-9)
        # the free flight after the last impact: h = v (t - t_k) - g/2 (t - t_k)^2
        tk, vk = sol.jump_times[-1], sol.post_jump_states[-1, 1]
        dt = 1.0 - tk
        assert sol.x_final[0] == pytest.approx(vk * dt - 0.5 * G * dt ** 2, rel=1e-9, abs=1e-12)


def test_sampled_data_members_with_different_periods():
    Ts = np.array([0.05, 0.1, 0.13, 0.3])
    X0 = np.tile(sampled_data.x0, (Ts.size, 1))
    sols = hybrid.solve_ensemble(loops(), X0, (0.0, 2.0), p=Ts[:, None], **TIGHT)
    for sol, T in zip(sols, Ts):
        n = int(math.floor(2.0 / T + 1e-9))
        # a sample exactly at t_end is not taken (t_end comes first), as in hybrid.solve
        expect = n - 1 if abs(n * T - 2.0) < 1e-12 else n
        assert sol.jump_count == expect and sol.termination is TC.T_END
        k = np.arange(1, sol.jump_count + 1)
        np.testing.assert_allclose(sol.jump_times, k * T, rtol=1e-13)
        # the plant at the sample instants is the exact discretisation
        np.testing.assert_allclose(sol.pre_jump_states[:, 0], sampled_data.samples(expect + 1, Ts=T)[1:],
                                   rtol=1e-8)
        ref = hybrid.solve(sampled_data.system(Ts=T), sampled_data.x0, (0.0, 2.0), **TIGHT)
        assert ref.jump_count == sol.jump_count
        np.testing.assert_allclose(sol.jump_times, ref.jump_times, rtol=1e-13)
        check_solution(sol, sampled_data.system(Ts=T), flow_map=False)


def timers():
    """tau' = 1 until tau >= T, then tau+ = 0, T+ = r T; the flow map is NaN once t > p[:, 2]."""
    def f(X, t, j, p):
        out = np.stack([np.ones(len(X)), np.zeros(len(X))], axis=1)
        out[t > p[:, 2]] = np.nan
        return out
    return hybrid.VectorizedSystem(
        f, lambda X, t, j, p: np.stack([np.zeros(len(X)), p[:, 1] * X[:, 1]], axis=1),
        jump_guard=lambda X, t, j, p: X[:, 1] - X[:, 0],
        flow_guard=lambda X, t, j, p: X[:, 0] - X[:, 1] - p[:, 0])


def test_members_that_end_differently_in_one_call():
    # p = (room past T before C is left, ratio of the periods, time after which f is NaN)
    p = np.array([[0.0, 1.0, 1e9],     # period 0.1 forever: j_max
                  [0.0, 1.0, 1e9],     # period 5: t_end after one jump
                  [0.0, 1.0, 2.55],    # f NaN after t = 2.55: NONFINITE
                  [0.0, 0.5, 1e9],     # period halving: ZENO at t = 2 T0
                  [-1.0, 1.0, 1e9]])   # C = {tau <= T - 1} left at tau = T - 1, outside D
    X0 = np.array([[0.0, 0.1], [0.0, 5.0], [0.0, 1.0], [0.0, 1.0], [0.0, 3.0]])
    sols = hybrid.solve_ensemble(timers(), X0, (0.0, 8.0), j_max=30, p=p, max_step=0.25, **TIGHT)
    causes = [s.termination for s in sols]
    assert causes == [TC.J_END, TC.T_END, TC.NONFINITE, TC.ZENO, TC.NOT_IN_C_OR_D], [s.message for s in sols]
    jend, tend, nan, zeno, out = sols
    assert jend.jump_count == 30 and jend.t_final == pytest.approx(3.0, rel=1e-12)
    np.testing.assert_allclose(jend.jump_times, 0.1 * np.arange(1, 31), rtol=1e-12)
    assert tend.jump_count == 1 and tend.t_final == 8.0 and tend.jump_times[0] == pytest.approx(5.0, rel=1e-14)
    # it ends at its last accepted point before the step that met the NaN (steps <= max_step)
    assert nan.jump_count == 2 and 2.55 - 0.25 <= nan.t_final <= 2.55 and "non-finite" in nan.message
    assert zeno.zeno_time == pytest.approx(2.0, rel=1e-6)
    k = np.arange(1, zeno.jump_count + 1)
    np.testing.assert_allclose(zeno.jump_times, 2.0 - 2.0 ** (1 - k), rtol=1e-12)
    assert out.jump_count == 0 and out.t_final == pytest.approx(2.0, rel=1e-12) and "outside D" in out.message
    # a member that has ended costs no more flow-map evaluations
    assert nan.nfev < tend.nfev and out.nfev < tend.nfev
    for s in sols:
        assert s.message


def test_step_limit_blowup_and_stall_are_per_member():
    sq = hybrid.VectorizedSystem(lambda X, t, j, p: p * X ** 2, lambda X, t, j, p: X,
                                 lambda X, t, j, p: np.ones(len(X)))
    sols = hybrid.solve_ensemble(sq, [[1.0], [1.0]], (0.0, 3.0), p=[[1.0], [0.0]])
    assert sols[0].termination is TC.BLOWUP and sols[0].t_final == pytest.approx(1.0, rel=1e-5)
    assert sols[1].termination is TC.T_END and sols[1].x_final[0] == 1.0
    ref = hybrid.solve(hybrid.HybridSystem(lambda x: x ** 2, lambda x: x), [1.0], (0.0, 3.0))
    assert ref.termination is TC.BLOWUP and sols[0].t_final == pytest.approx(ref.t_final, rel=1e-9)
    lim = hybrid.solve_ensemble(sq, [[1.0], [1.0]], (0.0, 3.0), p=[[1.0], [0.0]], max_steps=3)
    assert [s.termination for s in lim] == [TC.STEP_LIMIT, TC.STEP_LIMIT]
    assert lim[0].nsteps == 3 and "max_steps=3" in lim[0].message
    ref = hybrid.solve(hybrid.HybridSystem(lambda x: x ** 2, lambda x: x), [1.0], (0.0, 3.0), max_steps=3)
    assert ref.termination is TC.STEP_LIMIT and lim[0].t_final == pytest.approx(ref.t_final, rel=1e-8)
    # x' = -sign(x): chattering about 0 collapses the step size
    sign = hybrid.VectorizedSystem(lambda X, t, j, p: -np.sign(X), lambda X, t, j, p: X,
                                   lambda X, t, j, p: np.ones(len(X)))
    s = hybrid.solve_ensemble(sign, [[1.0]], (0.0, 3.0))[0]
    r = hybrid.solve(hybrid.HybridSystem(lambda x: -np.sign(x), lambda x: x), [1.0], (0.0, 3.0))
    assert s.termination is r.termination is TC.STALL
    assert s.t_final == pytest.approx(1.0, abs=1e-4)


def test_half_open_restart_and_chattering_as_hybrid_solve():
    # restitution 0: the ball lands at rest on D's boundary, and every jump maps (0, 0) to itself
    s = hybrid.solve_ensemble(balls(), [[1.0, 0.0]], (0.0, 3.0), p=[[0.0]])[0]
    r = hybrid.solve(bouncing_ball.system(lam=0.0), [1.0, 0.0], (0.0, 3.0))
    assert s.termination is r.termination is TC.ZENO
    assert s.jump_count == r.jump_count and "chattering" in s.message
    assert s.jump_times[0] == pytest.approx(math.sqrt(2 / G), rel=1e-12)
    # a member starting in D jumps at t0 first (jump priority)
    sols = hybrid.solve_ensemble(timers(), [[1.0, 1.0], [0.0, 1.0]], (0.0, 2.5), p=[[0, 1, 1e9]] * 2, **TIGHT)
    np.testing.assert_allclose(sols[0].jump_times, [0.0, 1.0, 2.0], atol=1e-12)
    np.testing.assert_allclose(sols[1].jump_times, [1.0, 2.0], rtol=1e-12)
    # half-open: the jump leaves x on D's boundary {x = 0}; it does not fire again, and the flow
    # (x' = +1 after the first jump) moves away from D
    away = hybrid.VectorizedSystem(lambda X, t, j, p: np.where(j[:, None] == 0, -1.0, 1.0) * np.ones_like(X),
                                   lambda X, t, j, p: X.copy(), jump_guard=lambda X, t, j, p: X[:, 0])
    s = hybrid.solve_ensemble(away, [[1.0], [2.0]], (0.0, 5.0), **TIGHT)
    H = hybrid.HybridSystem(lambda x, t, j: np.array([-1.0 if j == 0 else 1.0]), lambda x: x.copy(),
                            jump_set=Sublevel(lambda x: x[0]))
    for sol, x0 in zip(s, (1.0, 2.0)):
        ref = hybrid.solve(H, [x0], (0.0, 5.0), **TIGHT)
        assert sol.termination is ref.termination is TC.T_END
        assert sol.jump_count == ref.jump_count == 1
        assert sol.jump_times[0] == pytest.approx(x0, rel=1e-12)
        assert sol.x_final[0] == pytest.approx(5.0 - x0, rel=1e-9)


def test_one_member_agrees_with_hybrid_solve_and_p_none():
    thermo = hybrid.VectorizedSystem(
        lambda X, t, j, p: np.stack([-0.1 * (X[:, 0] - 10.0) + 2.5 * X[:, 1], np.zeros(len(X))], axis=1),
        lambda X, t, j, p: np.stack([X[:, 0], 1.0 - X[:, 1]], axis=1),
        jump_guard=lambda X, t, j, p: np.minimum(np.maximum(X[:, 1] - 0.5, X[:, 0] - 18.0),
                                                 np.maximum(0.5 - X[:, 1], 22.0 - X[:, 0])),
        flow_guard=lambda X, t, j, p: np.minimum(np.maximum(X[:, 1] - 0.5, 18.0 - X[:, 0]),
                                                 np.maximum(0.5 - X[:, 1], X[:, 0] - 22.0)))
    from hybrid.examples import thermostat
    s = hybrid.solve_ensemble(thermo, [thermostat.x0], thermostat.t_span, rtol=1e-9, atol=1e-11)[0]
    r = hybrid.solve(thermostat.system(), thermostat.x0, thermostat.t_span, rtol=1e-9, atol=1e-11)
    assert s.termination is r.termination is TC.T_END
    assert s.jump_count == r.jump_count >= 4
    np.testing.assert_allclose(s.jump_times, r.jump_times, rtol=1e-8)
    t_on, t_off = thermostat.phase_durations()
    np.testing.assert_allclose(np.diff(s.jump_times), np.where(np.arange(s.jump_count - 1) % 2, t_on, t_off),
                               rtol=1e-8)
    np.testing.assert_allclose(s.x[-1], r.x[-1], rtol=1e-7)
    check_solution(s, thermostat.system(), flow_map=False)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.floats(0.2, 3.0), st.floats(1.5, 4.0), st.floats(0.05, 0.9), st.floats(0.0, 0.9)),
                min_size=1, max_size=6))
def test_random_affine_members_match_individual_solves(members):
    """x' = b (c - x) with c > 1; D = {x >= 1}, x+ = r x: jump times in closed form."""
    P = np.array([(b, c, r) for b, c, r, _ in members])
    X0 = np.array([[x0 * 0.99] for *_, x0 in members])
    sys_v = hybrid.VectorizedSystem(lambda X, t, j, p: p[:, :1] * (p[:, 1:2] - X),
                                    lambda X, t, j, p: p[:, 2:3] * X,
                                    jump_guard=lambda X, t, j, p: 1.0 - X[:, 0])
    sols = hybrid.solve_ensemble(sys_v, X0, (0.0, 1e3), j_max=4, p=P, rtol=1e-9, atol=1e-12)
    for sol, (b, c, r), x0 in zip(sols, P, X0[:, 0]):
        H = hybrid.HybridSystem(lambda x, b=b, c=c: b * (c - x), lambda x, r=r: r * x,
                                jump_set=Sublevel(lambda x: 1.0 - x[0]))
        ref = hybrid.solve(H, [x0], (0.0, 1e3), j_max=4, rtol=1e-9, atol=1e-12)
        assert sol.termination is ref.termination is TC.J_END
        assert sol.jump_count == ref.jump_count == 4
        np.testing.assert_allclose(sol.jump_times, ref.jump_times, rtol=1e-8)
        first = math.log((c - x0) / (c - 1.0)) / b
        period = math.log((c - r) / (c - 1.0)) / b
        np.testing.assert_allclose(sol.jump_times, first + period * np.arange(4), rtol=1e-7)
        check_solution(sol, H, flow_map=False)


def test_bad_input_is_named():
    B = balls()
    with pytest.raises(ValueError, match="x0 must have shape"):
        hybrid.solve_ensemble(B, [1.0, 0.0], (0, 1), p=[[0.5]])
    with pytest.raises(ValueError, match="x0 has 3 columns"):
        hybrid.solve_ensemble(B, [[1.0, 0.0, 0.0]], (0, 1), p=[[0.5]])
    with pytest.raises(ValueError, match="x0 must be finite"):
        hybrid.solve_ensemble(B, [[1.0, 0.0], [np.nan, 0.0]], (0, 1), p=[[0.5], [0.5]])
    with pytest.raises(ValueError, match="p must have one row per member"):
        hybrid.solve_ensemble(B, [[1.0, 0.0]], (0, 1), p=[[0.5], [0.5]])
    for bad in (np.nan, np.inf, -1.0, 0.0):
        with pytest.raises(ValueError, match="rtol"):
            hybrid.solve_ensemble(B, [[1.0, 0.0]], (0, 1), p=[[0.5]], rtol=bad)
    with pytest.raises(ValueError, match="atol"):
        hybrid.solve_ensemble(B, [[1.0, 0.0]], (0, 1), p=[[0.5]], atol=[1e-9])
    with pytest.raises(ValueError, match="t_span"):
        hybrid.solve_ensemble(B, [[1.0, 0.0]], (1, 0), p=[[0.5]])
    with pytest.raises(TypeError, match="VectorizedSystem"):
        hybrid.solve_ensemble(bouncing_ball.system(), [[1.0, 0.0]], (0, 1))
    wrong_f = hybrid.VectorizedSystem(lambda X, t, j, p: X[:, :1], lambda X, t, j, p: X,
                                      lambda X, t, j, p: X[:, 0])
    with pytest.raises(ValueError, match=r"flow_map returned shape \(2, 1\).*expected \(2, 2\)"):
        hybrid.solve_ensemble(wrong_f, [[1.0, 0.0], [2.0, 0.0]], (0, 1))
    wrong_g = hybrid.VectorizedSystem(lambda X, t, j, p: np.ones_like(X), lambda X, t, j, p: X[0],
                                      lambda X, t, j, p: X[:, 0])
    with pytest.raises(ValueError, match=r"jump_map returned shape \(2,\)"):
        hybrid.solve_ensemble(wrong_g, [[-1.0, 0.0]], (0, 1))
    wrong_h = hybrid.VectorizedSystem(lambda X, t, j, p: np.ones_like(X), lambda X, t, j, p: X,
                                      lambda X, t, j, p: np.zeros(len(X) + 1))
    with pytest.raises(ValueError, match=r"jump_guard returned shape \(2,\) for 1 member"):
        hybrid.solve_ensemble(wrong_h, [[1.0, 0.0]], (0, 1))
    wrong_c = hybrid.VectorizedSystem(lambda X, t, j, p: np.ones_like(X), lambda X, t, j, p: X,
                                      lambda X, t, j, p: X[:, 0], flow_guard=lambda X, t, j, p: "in C")
    with pytest.raises(TypeError, match="flow_guard must return"):
        hybrid.solve_ensemble(wrong_c, [[1.0, 0.0]], (0, 1))
    with pytest.raises(TypeError, match="jump_guard must be"):
        hybrid.VectorizedSystem(lambda X, t, j, p: X, lambda X, t, j, p: X, None)


def test_user_exception_carries_a_note():
    def f(X, t, j, p):
        raise RuntimeError("boom")
    S = hybrid.VectorizedSystem(f, lambda X, t, j, p: X, lambda X, t, j, p: X[:, 0])
    with pytest.raises(RuntimeError, match="boom") as info:
        hybrid.solve_ensemble(S, [[1.0]], (0, 1))
    notes = getattr(info.value, "__notes__", None)
    if sys.version_info >= (3, 11):             # PEP 678: the note must be there
        assert notes and any("flow_map" in n and "members [0]" in n for n in notes), notes


def test_last_sliver_before_t_end_and_infinite_horizon():
    clock = hybrid.VectorizedSystem(lambda X, t, j, p: np.stack([np.ones(len(X)), np.zeros(len(X))], axis=1),
                                    lambda X, t, j, p: np.stack([np.zeros(len(X)), X[:, 1]], axis=1),
                                    jump_guard=lambda X, t, j, p: X[:, 1] - X[:, 0])
    # a jump one ulp before t_end leaves a room of one ulp: the run ends T_END, not STALL
    T = np.nextafter(1.0, 0.0)
    s = hybrid.solve_ensemble(clock, [[0.0, T], [0.0, 0.25]], (0.0, 1.0))
    assert [x.termination for x in s] == [TC.T_END, TC.T_END] and [x.t_final for x in s] == [1.0, 1.0]
    assert s[0].jump_count <= 1 and s[1].jump_count == 3
    # t_end = inf with a finite j_max, and no interior samples (event_scan=0)
    s = hybrid.solve_ensemble(clock, [[0.0, 0.3], [0.0, 0.7]], (0.0, np.inf), j_max=5, event_scan=0)
    for sol, T in zip(s, (0.3, 0.7)):
        assert sol.termination is TC.J_END
        np.testing.assert_allclose(sol.jump_times, T * np.arange(1, 6), rtol=1e-12)



def test_docstring_examples_run():
    # tests/test_doctests.py lists its modules; hybrid.ensemble's examples are run here
    import doctest

    import hybrid.ensemble
    result = doctest.testmod(hybrid.ensemble, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted >= 3 and result.failed == 0


def test_union_of_parts_hyeq_example_1_8():
    """D = {1} ∪ {2} as two parts: from x0 = 1 jump priority jumps 1, 2, 1, 2, ... at t = 0."""
    from hybrid.examples import priority
    parts = hybrid.VectorizedSystem(
        lambda X, t, j, p: -X, lambda X, t, j, p: 1.0 + np.mod(X, 2.0),
        jump_guard=lambda X, t, j, p: np.abs(X - np.array([1.0, 2.0])),          # (m, 2): x = 1, x = 2
        flow_guard=lambda X, t, j, p: np.maximum(-X[:, 0], X[:, 0] - 1.0))
    s = hybrid.solve_ensemble(parts, [[1.0], [0.5]], (0.0, 5.0), j_max=10)
    r = hybrid.solve(priority.system(), [1.0], (0.0, 5.0), j_max=10)
    assert s[0].termination is r.termination is TC.J_END
    np.testing.assert_array_equal(s[0].x[:, 0], r.x[:, 0])
    np.testing.assert_array_equal(s[0].x[:, 0], [1.0, 2.0] * 5 + [1.0])
    # from 0.5 it flows exp(-t) and never reaches D again
    assert s[1].termination is TC.T_END and s[1].jump_count == 0
    assert s[1].x_final[0] == pytest.approx(0.5 * math.exp(-5.0), rel=1e-5)
    # one part (the union folded into np.minimum) cannot tell the two boundaries apart
    one = hybrid.VectorizedSystem(parts.flow_map, parts.jump_map,
                                  jump_guard=lambda X, t, j, p: np.min(np.abs(X - np.array([1.0, 2.0])), axis=1),
                                  flow_guard=parts.flow_guard)
    assert hybrid.solve_ensemble(one, [[1.0]], (0.0, 5.0), j_max=10)[0].termination is TC.NOT_IN_C_OR_D
    bad = hybrid.VectorizedSystem(parts.flow_map, parts.jump_map, lambda X, t, j, p: np.zeros((len(X), 2, 1)))
    with pytest.raises(ValueError, match=r"jump_guard returned shape \(1, 2, 1\).*or \(1, k\)"):
        hybrid.solve_ensemble(bad, [[1.0]], (0.0, 1.0))


def test_a_member_does_not_depend_on_the_others():
    """Lockstep is bookkeeping only: a member solved in a crowd is the member solved alone."""
    rng = np.random.default_rng(7)
    N = 40
    lam, h0 = rng.uniform(0.4, 0.9, N), rng.uniform(0.3, 2.0, N)
    X0 = np.c_[h0, np.zeros(N)]
    crowd = hybrid.solve_ensemble(balls(), X0, (0.0, 12.0), p=lam[:, None])
    for m in (0, 17, 39):
        alone = hybrid.solve_ensemble(balls(), X0[m:m + 1], (0.0, 12.0), p=lam[m:m + 1, None])[0]
        assert alone.termination is crowd[m].termination
        assert alone.jump_count == crowd[m].jump_count and alone.nsteps == crowd[m].nsteps
        # bit for bit: the solver's arithmetic is element by element (and so are these maps)
        np.testing.assert_array_equal(alone.t, crowd[m].t)
        np.testing.assert_array_equal(alone.x, crowd[m].x)


def test_dense_output_on_request():
    Ts = np.array([0.1, 0.13])
    sols = hybrid.solve_ensemble(loops(), np.tile(sampled_data.x0, (2, 1)), (0.0, 1.0), p=Ts[:, None],
                                 dense_output=True, **TIGHT)
    for sol, T in zip(sols, Ts):
        assert all(seg.dense is not None for seg in sol.segments if seg.t.size > 1)
        check_solution(sol, sampled_data.system(Ts=T))            # with the flow-map oracle
        for seg in sol.segments:
            if seg.t.size > 1:
                # through its samples, and the timer tau = t - t_start in between
                np.testing.assert_allclose(seg(seg.t), seg.x, rtol=1e-12, atol=1e-14)
                tm = 0.5 * (seg.t[:-1] + seg.t[1:])
                np.testing.assert_allclose(seg(tm)[:, 2], tm - seg.t_start, rtol=1e-12, atol=1e-14)
    # the ball: the interpolant of a quadratic flight is the flight itself
    s = hybrid.solve_ensemble(balls(), [[1.0, 0.0]], (0.0, 2.0), p=[[0.8]], dense_output=True)[0]
    seg = s.segment(1)
    tk, vk = seg.t_start, seg.x[0, 1]
    tt = np.linspace(seg.t_start, seg.t_end, 7)
    np.testing.assert_allclose(seg(tt)[:, 0], vk * (tt - tk) - 0.5 * G * (tt - tk) ** 2, rtol=1e-9, atol=1e-12)
    assert np.allclose(s.interpolate(float(tt[3]), 1), seg(tt[3]))
    assert hybrid.solve_ensemble(balls(), [[1.0, 0.0]], (0.0, 2.0), p=[[0.8]])[0].segments[1].dense is None
    with pytest.raises(TypeError, match="dense_output"):
        hybrid.solve_ensemble(balls(), [[1.0, 0.0]], (0.0, 2.0), p=[[0.8]], dense_output="yes")


def _recording(system):
    """``system`` with a jump guard that counts the (t, state) pairs it is evaluated at."""
    seen = collections.Counter()

    def guard(X, t, j, p):
        seen.update((float(tt), x.tobytes()) for x, tt in zip(X, t))
        return system.jump_guard(X, t, j, p)
    return hybrid.VectorizedSystem(system.flow_map, system.jump_map, guard, system.flow_guard), seen


def test_a_jump_does_not_evaluate_the_jump_guard_again():
    """The half-open rule compares the jump guard's parts after a jump with those before it: the
    ones its caller evaluated at that state (the event, x0, or the jump before), not new calls."""
    # the ball: each pre-jump state is evaluated twice, where the crossing is located and for the
    # parts at the event
    vs, seen = _recording(balls())
    sol = hybrid.solve_ensemble(vs, [[1.0, 0.0]], (0.0, 2.5), p=[[0.8]])[0]
    ks = sol.jump_indices
    assert sol.jump_count >= 3
    assert [seen[(float(sol.t[k]), sol.x[k - 1].tobytes())] for k in ks] == [2] * ks.size
    # a counter that starts in D and jumps on at once: each pre-jump state once (x0, then the
    # parts after each jump)
    counter = hybrid.VectorizedSystem(lambda X, t, j, p: np.zeros_like(X), lambda X, t, j, p: X - 1.0,
                                      jump_guard=lambda X, t, j, p: 0.5 - X[:, 0])
    vs, seen = _recording(counter)
    sol = hybrid.solve_ensemble(vs, [[3.2], [1.7]], (0.0, 1.0))
    assert [s.jump_count for s in sol] == [3, 2]
    for s in sol:
        assert [seen[(0.0, s.x[k - 1].tobytes())] for k in s.jump_indices] == [1] * s.jump_count
        np.testing.assert_array_equal(s.x[s.jump_indices], s.x[s.jump_indices - 1] - 1.0)


def _locate_fixture(guard_of_t=None):
    """An _Ensemble for three members, a linear interpolant x(t) = 1 - t on [0, 1] for each, and a
    guard that records (row, t) of every evaluation: x - level[row], or guard_of_t(t)."""
    from hybrid.ensemble import _Dense, _Ensemble
    X0 = np.ones((3, 1))
    ens = _Ensemble(balls(), X0, 0.0, 1.0, 10, 0, None, 1e-6, np.array([1e-9]), np.inf, None, 4, 1e-9, 50,
                    1e-6, 10, False)
    z = np.zeros((3, 1))
    dense = _Dense(np.zeros(3), np.ones(3), X0, -np.ones((3, 1)), z, z, z)
    level = np.array([0.3, 0.5, 0.7])
    calls = []

    def guard(X, t, j, rows):
        calls.extend(zip(rows.tolist(), t.tolist()))
        return X[:, 0] - level[rows] if guard_of_t is None else guard_of_t(t)
    return ens, dense, guard, calls


def test_locate_takes_the_guard_values_it_is_given():
    """_locate evaluates the guard at a bracket's end only where the caller does not hold it (NaN);
    it returns the times of a call that holds nothing, with exactly the held evaluations fewer."""
    ens, dense, guard, calls = _locate_fixture()
    rows, j = np.arange(3), np.zeros(3, dtype=np.int64)
    ta, tb = np.full(3, 0.2), np.full(3, 0.8)
    nan = np.full(3, np.nan)
    ref = ens._locate(guard, dense, rows, j, ta, tb, False, nan, nan)
    np.testing.assert_allclose(ref, [0.7, 0.5, 0.3], rtol=1e-15)
    ref_calls = collections.Counter(calls)
    g_a, g_b = guard(dense.at_t(ta), ta, j, rows), guard(dense.at_t(tb), tb, j, rows)      # what it holds
    for ga, gb, held in (([g_a[0], g_a[1], np.nan], [np.nan, g_b[1], np.nan], [(0, 0.2), (1, 0.2), (1, 0.8)]),
                         (g_a, g_b, [(r, t) for r in range(3) for t in (0.2, 0.8)])):
        calls.clear()
        out = ens._locate(guard, dense, rows, j, ta, tb, False, np.array(ga), np.array(gb))
        np.testing.assert_array_equal(out, ref)
        assert ref_calls - collections.Counter(calls) == collections.Counter(held)
        assert not collections.Counter(calls) - ref_calls


def test_locate_keeps_the_probes_value_at_a_flow_start_on_the_boundary():
    """A flow that starts on D's boundary, leaves it and comes back: the probe toward the start
    brackets the crossing with its last outside point, whose guard value it has already."""
    ens, dense, guard, calls = _locate_fixture(lambda t: -(t - 0.2) * (t - 0.6))
    rows, j = np.arange(1), np.zeros(1, dtype=np.int64)
    out = ens._locate(guard, dense.take(rows), rows, j, np.array([0.2]), np.array([1.0]), False,
                      np.full(1, np.nan), np.full(1, np.nan))
    assert out[0] == pytest.approx(0.6, abs=1e-15)
    ts = [t for _, t in calls]
    assert ts[:3] == [0.2, 0.2 + 0.8 * 0.5, 0.2 + (0.2 + 0.8 * 0.5 - 0.2) * 0.5]      # start, the probes
    assert len(ts) == len(set(ts))                           # no time evaluated twice


@pytest.mark.parametrize("scan", [4, 0])
def test_held_guard_values_give_the_run_that_evaluates_them_again(monkeypatch, scan):
    # _events hands _locate the guard values it holds at the bracket's ends; a value from the wrong
    # sample would move the located times. The same run with every held value dropped (NaN: _locate
    # evaluates it) must give the same bits.
    from hybrid.ensemble import _Ensemble
    x0 = np.column_stack([np.linspace(0.5, 2.0, 20), np.zeros(20)])
    p = np.linspace(0.5, 0.9, 20)[:, None]
    a = hybrid.solve_ensemble(balls(), x0, (0.0, 5.0), p=p, event_scan=scan)
    orig = _Ensemble._locate

    def unheld(self, guard, dense, rows, j, ta, tb, rising, ga, gb):
        return orig(self, guard, dense, rows, j, ta, tb, rising, np.full_like(ga, np.nan), np.full_like(gb, np.nan))
    monkeypatch.setattr(_Ensemble, "_locate", unheld)
    b = hybrid.solve_ensemble(balls(), x0, (0.0, 5.0), p=p, event_scan=scan)
    assert sum(s.jump_count for s in a) > 100
    for u, v in zip(a, b):
        assert u.t.tobytes() == v.t.tobytes() and u.x.tobytes() == v.x.tobytes() and u.j.tobytes() == v.j.tobytes()


def test_a_guard_that_is_nan_only_where_a_member_jumps_ends_that_member_nonfinite():
    # the scan samples are numbers, but each of the first two members' crossing of x = 1 lies in its
    # guard's NaN band (p): they jumped from a point where the guard is NaN, neither in D nor out of it
    def hd(X, t, j, p):
        return np.where((X[:, 0] > p[:, 0]) & (X[:, 0] <= 1.0), np.nan, 1.0 - X[:, 0])

    H = hybrid.VectorizedSystem(flow_map=lambda X, t, j, p: np.ones_like(X), jump_map=lambda X, t, j, p: X - 10,
                                jump_guard=hd)
    sols = hybrid.solve_ensemble(H, np.zeros((3, 1)), (0.0, 3.0), p=[[0.9999], [0.99999999], [2.0]])
    for s in sols[:2]:
        assert s.termination is hybrid.TerminationCause.NONFINITE and s.jump_count == 0, s.message
        assert "a guard returned NaN where its event was located" in s.message and s.t_final < 0.9999
    assert sols[2].termination is hybrid.TerminationCause.T_END and sols[2].jump_times == pytest.approx([1.0], abs=1e-12)


def _paired_flow(X, t, j, p):
    out = np.zeros_like(X)
    out[:, 0] = 1.0
    return out


def _paired_jump(X, t, j, p):
    Y = X.copy()
    Y[:, 0] = 0.0
    Y[:, 1] = X[:, 1] * np.where(X[:, 2] > 0.5, p[:, 0], 1.0)
    Y[:, 2] = 1.0 - X[:, 2]
    return Y


#: flows L, L, p L, p L, ...: (tau, L, parity), a jump at tau >= L shrinks L by p every second time
PAIRED = hybrid.VectorizedSystem(flow_map=_paired_flow, jump_map=_paired_jump,
                                 jump_guard=lambda X, t, j, p: X[:, 1] - X[:, 0])


def _paired_alone(q, L0, t_span):
    """The same member as one hybrid.solve."""
    H = hybrid.HybridSystem(lambda x: _paired_flow(x[None], 0, 0, None)[0],
                            lambda x: _paired_jump(x[None], 0, 0, np.array([[q]]))[0],
                            jump_set=Sublevel(lambda x: x[1] - x[0]))
    return hybrid.solve(H, [0.0, L0, 0.0], t_span)


def test_the_paired_zeno_rule_as_hybrid_solve():
    # p = 0.8, 0.5: Zeno at 2 / (1 - p); p = 1: periodic, not Zeno
    ps = [0.8, 0.5, 1.0]
    sols = hybrid.solve_ensemble(PAIRED, np.tile([0.0, 1.0, 0.0], (3, 1)), (0.0, 20.0), p=[[q] for q in ps])
    for q, s in zip(ps, sols):
        one = _paired_alone(q, 1.0, (0.0, 20.0))
        assert s.termination is one.termination and s.jump_count == one.jump_count
        if q < 1:
            assert s.termination is TC.ZENO and "contracting in pairs" in s.message
            assert s.zeno_time == pytest.approx(2.0 / (1.0 - q), rel=1e-9)
        else:
            assert s.termination is TC.T_END


def test_the_paired_rule_far_from_t0_as_hybrid_solve():
    # from t = 1e6: halving pairs of a 0.004 s run end by the paired rule at numerically zero length;
    # a 0.16 s run at 0.75 a pair shrinks below the resolution first and ends by the burst rule
    cases = [(0.5, 0.001), (0.75, 0.02), (0.75, 0.1)]
    sols = hybrid.solve_ensemble(PAIRED, [[0.0, L0, 0.0] for _, L0 in cases], (1e6, 1e6 + 5.0),
                                 p=[[lam] for lam, _ in cases])
    for (lam, L0), s in zip(cases, sols):
        one = _paired_alone(lam, L0, (1e6, 1e6 + 5.0))
        assert (s.termination, s.jump_count) == (one.termination, one.jump_count) and s.termination is TC.ZENO
        assert s.message.split(";")[0] == one.message.split(";")[0]
    assert "reached numerically zero length" in sols[0].message and "burst" in sols[1].message
    assert "contracting in pairs" in sols[2].message


def test_an_unbounded_horizon_that_nothing_ends_says_time_overflowed():
    # x' = 1 on t_span=(0, inf), no jumps: the step grew tenfold a step until t + h overflowed; the
    # ensemble then looped for ever on t = inf (hybrid.solve ended NONFINITE after 311 steps)
    H = hybrid.VectorizedSystem(flow_map=lambda X, t, j, p: np.ones_like(X), jump_map=lambda X, t, j, p: X,
                                jump_guard=lambda X, t, j, p: np.full(len(X), 1.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sols = hybrid.solve_ensemble(H, [[1.0], [2.0]], (0.0, math.inf))
    one = hybrid.solve(hybrid.HybridSystem(lambda x: np.array([1.0]), lambda x: x), [1.0], (0.0, math.inf))
    for s in sols:
        assert s.termination is TC.NONFINITE and "time overflowed the float range" in s.message
        assert s.nsteps < 1000 and 1e300 < s.t_final < math.inf
    assert sols[0].t_final == pytest.approx(one.t_final, rel=1e-6)
