"""Regression tests for issue 8: a solve always ends with a stated cause, Zeno rules invariant under
shifts of time and the horizon, grazing contacts, and HyEQ's hybrid time domain."""

import math
import re
import warnings

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import hybrid
from hybrid import HybridSolution, HybridSystem, Priority, TerminationCause as TC, check_functions, solve
from hybrid.examples import bouncing_ball, zeno
from hybrid.sets import Sublevel, Superlevel, everywhere, nowhere
from hybrid.testing import check_solution, check_time_domain


def timer(period=1.0):
    """tau' = 1 on C = {tau <= T}, jump to 0 on D = {tau >= T}."""
    return HybridSystem(lambda x: np.array([1.0]), lambda x: np.array([0.0]),
                        flow_set=Sublevel(lambda x: x[0] - period), jump_set=Sublevel(lambda x: period - x[0]))


def sampled_1khz():
    """x' = u, u held; every 1 ms u <- -x (a 1 kHz sampled-data loop). State (x, u, tau)."""
    T = 1e-3
    return HybridSystem(lambda x: np.array([x[1], 0.0, 1.0]), lambda x: np.array([x[0], -x[0], 0.0]),
                        flow_set=Sublevel(lambda x: x[2] - T), jump_set=Sublevel(lambda x: T - x[2]))


# ---------------------------------------------------------------------------------------------
# 1. time scales follow |t| and the flows, never the length of t_span
# ---------------------------------------------------------------------------------------------
class TestTimeScales:
    def test_1khz_loop_on_a_huge_horizon_is_not_zeno(self):
        sol = solve(sampled_1khz(), [1.0, -1.0, 0.0], (0.0, 1e9), j_max=2000, max_step=1e-3)
        assert sol.termination is TC.J_END, sol.message
        assert sol.jump_count == 2000 and sol.t_final == pytest.approx(2.0, abs=1e-9)
        # x_{k+1} = (1 - T) x_k
        assert sol.x_final[0] == pytest.approx((1 - 1e-3) ** 2000, rel=1e-6)

    def test_timer_on_infinite_horizon_keeps_its_period(self):
        sol = solve(timer(), [0.0], (0.0, math.inf), j_max=100)
        assert sol.termination is TC.J_END, sol.message
        assert np.max(np.abs(np.diff(sol.jump_times) - 1.0)) < 1e-12
        assert sol.t_final == pytest.approx(100.0, abs=1e-10)

    @pytest.mark.parametrize("t0", [0.0, 1e4, 1e6])
    def test_ball_zeno_found_far_from_t0(self, t0):
        sol = solve(bouncing_ball.system(lam=0.8), [1.0, 0.0], (t0, t0 + 20.0))
        assert sol.termination is TC.ZENO, sol.message
        assert sol.jump_count == 63
        assert sol.zeno_time - t0 == pytest.approx(bouncing_ball.zeno_time(lam=0.8), rel=1e-6)

    def test_first_step_carried_is_clamped(self):
        # the step carried from flow to flow may not grow without bound on (0, inf)
        sol = solve(timer(), [0.0], (0.0, math.inf), j_max=30)
        assert np.allclose(sol.flow_lengths[:-1], 1.0, rtol=0, atol=1e-12)   # the last one ends at the jump
        assert sol.shortest_flow_length == 0.0 and sol.longest_flow_length == pytest.approx(1.0, abs=1e-12)


# ---------------------------------------------------------------------------------------------
# 2. every solve ends, with a cause that says what happened
# ---------------------------------------------------------------------------------------------
class TestEveryRunEnds:
    def test_nan_flow_map_ends_nonfinite(self):
        H = HybridSystem(lambda x: np.array([np.nan if x[0] > 0.5 else 1.0]), lambda x: x)
        sol = solve(H, [0.0], (0.0, 2.0))
        assert sol.termination is TC.NONFINITE and "flow map returned [nan]" in sol.message
        # the run ends at the last accepted point before the step whose stages met the NaN
        assert sol.t_final < 0.5 and np.all(np.isfinite(sol.x))
        bad_x = float(sol.message.split("x=[")[1].split("]")[0])
        assert bad_x > 0.5

    def test_nan_flow_map_at_x0_is_named_at_once(self):
        H = HybridSystem(lambda x: np.array([np.nan]), lambda x: x)
        with pytest.raises(ValueError, match="flow_map returned a non-finite value"):
            solve(H, [0.0], (0.0, 1.0))
        assert solve(H, [0.0], (0.0, 1.0), check=False).termination is TC.NONFINITE

    @pytest.mark.parametrize("method", ["RK45", "Radau", "BDF"])
    def test_infinite_flow_map_ends_nonfinite(self, method):
        H = HybridSystem(lambda x: np.array([np.inf if x[0] > 0.5 else 1.0]), lambda x: x)
        sol = solve(H, [0.0], (0.0, 2.0), method=method)
        assert sol.termination is TC.NONFINITE, sol.message

    @pytest.mark.parametrize("kw, exc, match", [
        (dict(atol=math.nan), ValueError, "atol"), (dict(atol=[1e-9, 1e-9]), ValueError, "atol"),
        (dict(rtol=math.inf), ValueError, "rtol"), (dict(max_step=1e-300), ValueError, "max_step"),
        (dict(max_step=math.nan), ValueError, "max_step"), (dict(j_max=None), TypeError, "j_max"),
        (dict(j_max=math.nan), ValueError, "j_max"), (dict(j_max=-1), ValueError, "j_max"),
        (dict(j_max=2.5), ValueError, "j_max"), (dict(j0=1.5), TypeError, "j0"),
        (dict(first_step=math.inf), ValueError, "first_step"), (dict(zeno_ratio=0.0), ValueError, "zeno_ratio"),
        (dict(on_zeno=3), TypeError, "on_zeno"), (dict(max_steps=0), ValueError, "max_steps"),
        (dict(priority="sideways"), ValueError, "priority"),
    ])
    def test_bad_options_are_named(self, kw, exc, match):
        with pytest.raises(exc, match=match):
            solve(timer(), [0.0], (0.0, 1.0), **kw)

    def test_infinite_horizon_needs_finite_j_max(self):
        with pytest.raises(ValueError, match="finite j_max"):
            solve(timer(), [0.0], (0.0, math.inf), j_max=math.inf)

    def test_chattering_pure_flow_ends_stall(self):
        H = HybridSystem(lambda x: -np.sign(x), lambda x: x)
        for method in ("RK45", "Radau"):
            sol = solve(H, [1.0], (0.0, 10.0), method=method)
            assert sol.termination is TC.STALL, sol.message
            assert "step size collapsed" in sol.message and "x=" in sol.message
            assert sol.t_final == pytest.approx(1.0, abs=1e-3)

    def test_x_squared_is_blowup_and_not_solver_failed(self):
        sol = solve(HybridSystem(lambda x: x ** 2, lambda x: x), [1.0], (0.0, 2.0))
        assert sol.termination is TC.BLOWUP and "finite-time escape" in sol.message
        assert sol.t_final == pytest.approx(1.0, abs=1e-3) and not sol.success

    def test_step_limit_bounds_the_run(self):
        sol = solve(HybridSystem(lambda x: -x, lambda x: x), [1.0], (0.0, 1e9), max_step=1e-3, max_steps=500)
        assert sol.termination is TC.STEP_LIMIT and sol.nsteps == 500

    @pytest.mark.parametrize("x0", [[0.0], [1.0]])       # outside and inside D
    def test_j_max_zero_makes_no_jump(self, x0):
        sol = solve(timer(), x0, (0.0, 5.0), j_max=0)
        assert sol.jump_count == 0 and sol.termination is TC.J_END

    def test_user_exception_is_kept_with_a_note(self):
        class TwoArgs(Exception):
            def __init__(self, code, detail):
                super().__init__(code, detail)

        def f(x):
            if x[0] > 0.5:
                raise TwoArgs(7, "no")
            return np.array([1.0])

        with pytest.raises(TwoArgs) as info:
            solve(HybridSystem(f, lambda x: x), [0.0], (0.0, 1.0))
        assert info.value.args == (7, "no")
        assert any("flow_map" in n and "x=" in n for n in info.value.__notes__)

        def g(x):
            raise TwoArgs(1, "jump")
        with pytest.raises(TwoArgs) as info:
            solve(HybridSystem(lambda x: np.array([1.0]), g, flow_set=Sublevel(lambda x: x[0] - 1),
                               jump_set=Superlevel(lambda x: x[0] - 1)), [0.0], (0.0, 2.0))
        assert any("jump_map" in n and "j=0" in n for n in info.value.__notes__), info.value.__notes__

    @pytest.mark.parametrize("guard, what", [(lambda x: np.array([x[0], 1.0]), "ndarray"),
                                             (lambda x: None, "NoneType"), (lambda x: "far", "str")])
    def test_bad_guard_is_named(self, guard, what):
        H = HybridSystem(lambda x: np.array([1.0]), lambda x: x, jump_set=Sublevel(guard, name="bad"))
        with pytest.raises(TypeError, match=f"'bad' must return one real number.*{what}"):
            solve(H, [0.0], (0.0, 1.0))

    def test_bad_guard_mid_run_is_named(self):
        H = HybridSystem(lambda x: np.array([1.0]), lambda x: x,
                         jump_set=Sublevel(lambda x: None if x[0] > 0.5 else 1.0, name="late"))
        with pytest.raises(TypeError, match="'late'.*real number"):
            solve(H, [0.0], (0.0, 1.0))

    def test_output_shape_change_mid_run(self):
        calls = [0]

        def f(x):
            calls[0] += 1
            return np.array([1.0]) if calls[0] < 20 else np.array([1.0, 2.0])
        with pytest.raises(ValueError, match="must not change during a run"):
            solve(HybridSystem(f, lambda x: x), [0.0], (0.0, 1.0))

    def test_check_functions_names_the_culprit(self):
        H = HybridSystem(lambda x: np.array([x[0], 1.0]), lambda x: np.array([np.inf, 0.0]),
                         flow_set=Sublevel(lambda x: x[0], name="h"), jump_set=Sublevel(lambda x: x[1], name="v"))
        vals = check_functions(H, [1.0, 2.0], jump=False)
        assert vals["flow_set.h"] == 1.0 and vals["jump_set.v"] == 2.0
        with pytest.raises(ValueError, match="jump_map returned a non-finite"):
            check_functions(H, [1.0, 2.0], jump=True)
        assert check_functions(H, [1.0, 2.0], jump=None)["jump_map"] is None    # x not in D
        H3 = HybridSystem(lambda x: np.zeros(3), lambda x: x)
        with pytest.raises(ValueError, match="flow_map returned shape"):
            check_functions(H3, [1.0, 2.0])


# ---------------------------------------------------------------------------------------------
# 3. grazing and thin sets
# ---------------------------------------------------------------------------------------------
class TestGrazing:
    def test_tangential_touch_is_a_jump(self):
        # x = 2t - t^2 touches D = {x >= 1} at t = 1 only
        H = HybridSystem(lambda x: np.array([2 - 2 * x[1], 1.0]), lambda x: np.array([x[0], x[1] + 10]),
                         flow_set=everywhere, jump_set=Superlevel(lambda x: x[0] - 1))
        sol = solve(H, [0.0, 0.0], (0.0, 3.0))
        assert sol.jump_count == 1 and sol.jump_times[0] == pytest.approx(1.0, abs=1e-6)
        assert solve(H, [0.0, 0.0], (0.0, 3.0), event_scan=0).jump_count == 0   # step ends alone miss it

    def test_sine_touching_its_maximum(self):
        # x1 = sin t (harmonic oscillator), D = {x1 >= 1}: caught where the integration error is below set_tol
        H = HybridSystem(lambda x: np.array([x[1], -x[0], 0.0]), lambda x: np.array([x[0], x[1], 1.0]),
                         flow_set=everywhere, jump_set=Superlevel(lambda x: x[0] - 1) & Sublevel(lambda x: x[2] - 0.5))
        sol = solve(H, [0.0, 1.0, 0.0], (0.0, 3.0), rtol=1e-10, atol=1e-12)
        assert sol.jump_count == 1 and sol.jump_times[0] == pytest.approx(math.pi / 2, abs=1e-4)
        loose = solve(H, [0.0, 1.0, 0.0], (0.0, 3.0), set_tol=1e-6)   # default rtol: error 2e-7
        assert loose.jump_count == 1

    def test_thin_set_crossed_within_one_step(self):
        H = HybridSystem(lambda x: np.array([1.0, 0.0]), lambda x: np.array([x[0], 1.0]), flow_set=everywhere,
                         jump_set=Superlevel(lambda x: x[0] - 1) & Sublevel(lambda x: x[0] - 1.01)
                         & Sublevel(lambda x: x[1] - 0.5))
        sol = solve(H, [0.0, 0.0], (0.0, 50.0))
        assert sol.jump_count == 1 and sol.jump_times[0] == pytest.approx(1.0, abs=1e-12)
        check_solution(sol, H)

    @pytest.mark.parametrize("t0", [0.0, 1e3, 1e5])
    def test_a_thin_set_is_found_whatever_the_start_time(self, t0):
        # a set 1e-7 wide in x (and in t): the bounded search over t itself had a tolerance of
        # sqrt(eps) |t| (1.5 ms at t = 1e5 s), so the same system shifted in time missed it
        H = HybridSystem(lambda x: np.array([1.0]), lambda x: np.array([-1000.0]),
                         jump_set=Sublevel(lambda x: 5.0 - x[0]) & Sublevel(lambda x: x[0] - 5.0 - 1e-7))
        sol = solve(H, [0.0], (t0, t0 + 10.0), j_max=1)
        assert sol.jump_count == 1 and sol.jump_times[0] - t0 == pytest.approx(5.0, abs=1e-6)

    def test_near_miss_is_not_a_jump(self):
        H = HybridSystem(lambda x: np.array([2 - 2 * x[1], 1.0]), lambda x: np.array([x[0], x[1] + 10]),
                         flow_set=everywhere, jump_set=Superlevel(lambda x: x[0] - 1.001))
        assert solve(H, [0.0, 0.0], (0.0, 3.0)).jump_count == 0


# ---------------------------------------------------------------------------------------------
# 4. HyEQ's hybrid time domain
# ---------------------------------------------------------------------------------------------
class TestTimeDomain:
    def test_j0_and_j_max_count_from_it(self):
        sol = solve(timer(), [0.0], (0.0, 10.0), j_max=3, j0=5)
        assert sol.j[0] == 5 and sol.j_final == 8 and sol.jump_count == 3
        assert sol.segment(6).t_start == pytest.approx(1.0)

    @pytest.mark.parametrize("split", ["t", "j"])
    def test_continuation_gives_the_same_arc(self, split):
        H = bouncing_ball.system(lam=0.8)
        kw = dict(rtol=1e-10, atol=1e-12)
        whole = solve(H, [1.0, 0.0], (0.0, 3.0), **kw)
        first = solve(H, [1.0, 0.0], (0.0, 1.9), **kw) if split == "t" else solve(H, [1.0, 0.0], (0.0, 3.0), 4, **kw)
        rest = solve(H, first, 3.0, j_max=10**6, **kw)
        assert rest.j[0] == first.j_final and rest.t[0] == first.t_final
        assert first.jump_count + rest.jump_count == whole.jump_count
        assert np.allclose(np.r_[first.jump_times, rest.jump_times], whole.jump_times, rtol=0, atol=1e-10)
        assert np.allclose(rest.x_final, whole.x_final, atol=1e-8)
        # the same from a plain (x, t, j)
        plain = solve(H, first.x_final, (first.t_final, 3.0), j0=first.j_final, **kw)
        assert plain.j_final == whole.j_final

    @pytest.mark.parametrize("t, j, what", [([0, 2, 1], [0, 0, 0], "t decreases at sample 2"),
                                            ([0, 1, 2], [0, 0, 1], "a jump (j + 1) must be two samples at one t"),
                                            ([0, 1, 1], [0, 0, 2], "j must stay or rise by 1"),
                                            ([0, 1, 1], [0, 0, 0.5], "j must hold whole numbers"),
                                            ([0, float("nan"), 1], [0, 0, 0], "t must be finite")])
    def test_arrays_that_are_no_hybrid_time_domain_are_refused(self, t, j, what):
        with pytest.raises(ValueError, match=re.escape(what)):
            HybridSolution.from_arrays(t, j, [[0.0], [1.0], [2.0]])

    def test_interpolate_takes_a_sequence_of_times(self):
        sol = solve(bouncing_ball.system(lam=0.8), [1.0, 0.0], (0.0, 2.0))
        got = sol.interpolate([0.2, 0.5, 1.0])
        assert got.shape == (3, 2)
        assert all(np.array_equal(got[k], sol.interpolate(tk)) for k, tk in enumerate([0.2, 0.5, 1.0]))
        assert sol.interpolate([]).shape == (0, 2)

    def test_solution_from_arrays(self):
        t = [0.0, 1.0, 1.0, 1.5, 1.5, 1.5, 4.0]
        j = [0, 0, 1, 1, 2, 3, 3]
        x = np.arange(7.0)
        sol = HybridSolution(t, j, x)
        check_time_domain(sol)
        assert sol.jump_count == 3 and list(sol.jump_times) == [1.0, 1.5, 1.5]
        assert list(sol.flow_lengths) == [1.0, 0.5, 0.0, 2.5]
        assert sol.shortest_flow_length == 0.0 and sol.longest_flow_length == 2.5
        assert HybridSolution.from_arrays(t, j, x).termination is TC.T_END
        r = sol.restrict(t=(0.5, 2.0), j=(1, 3))
        assert list(r.t) == [1.0, 1.5, 1.5, 1.5] and list(r.j) == [1, 1, 2, 3] and r.jump_count == 2
        assert list(sol.restrict(j=1).x[:, 0]) == [2.0, 3.0]
        with pytest.raises(ValueError, match="no samples"):
            sol.restrict(t=(10.0, 11.0))
        assert np.allclose(sol.evaluate(lambda x, t, j: x[0] + 10 * j), np.arange(7.0) + 10 * np.array(j))
        y = sol.transform(lambda x: np.array([2 * x[0], -x[0]]), state_names=("a", "b"))
        assert y.x.shape == (7, 2) and list(y.j) == j and y.state("b")[-1] == -6.0
        t_sel, x_sel = sol.select(1)
        assert list(t_sel) == [1.0, 1.5]

    def test_priority_enum_case_insensitive(self):
        H = HybridSystem(lambda x: np.array([1.0]), lambda x: np.array([0.0]),
                         flow_set=Sublevel(lambda x: x[0] - 2.0), jump_set=Superlevel(lambda x: x[0] - 1.0))
        a = solve(H, [0.0], (0.0, 5.0), priority=Priority.FLOW)
        b = solve(H, [0.0], (0.0, 5.0), priority="Flow")
        assert np.allclose(a.jump_times, [2.0, 4.0]) and np.array_equal(a.jump_times, b.jump_times)
        assert Priority("JUMP") is Priority.JUMP and Priority.RANDOM == "random"

    def test_a_burst_that_ends_is_not_zeno(self):
        # 200 instantaneous jumps x -> x - 1 while x >= 0.5: HyEQ runs them all; so do we
        H = HybridSystem(lambda x: np.array([0.0]), lambda x: x - 1.0, flow_set=everywhere,
                         jump_set=Superlevel(lambda x: x[0] - 0.5))
        sol = solve(H, [200.0], (0.0, 1.0))
        assert sol.termination is TC.T_END and sol.jump_count == 200 and sol.x_final[0] == 0.0

    def test_an_endless_burst_is_zeno(self):
        cyc = HybridSystem(lambda x: np.array([0.0]), lambda x: -x, flow_set=everywhere, jump_set=everywhere)
        sol = solve(cyc, [1.0], (0.0, 1.0), zeno_jumps=20)
        assert sol.termination is TC.ZENO and sol.jump_count == 20 and "repeating" in sol.message
        up = HybridSystem(lambda x: np.array([0.0]), lambda x: x + 1.0, flow_set=nowhere, jump_set=everywhere)
        sol = solve(up, [0.0], (0.0, 1.0), j_max=math.inf, zeno_jumps=10)
        assert sol.termination is TC.ZENO and sol.jump_count == 1000 and "did not end" in sol.message

    def test_zeno_completion_continues_past_the_accumulation(self):
        # ball with a rest flag q: once the impacts accumulate, on_zeno puts it at rest on the floor
        g = 9.81
        H = HybridSystem(lambda x: np.array([x[1], -g * (1 - x[2]), 0.0]),
                         lambda x: np.array([0.0, -0.8 * x[1], x[2]]),
                         flow_set=Sublevel(lambda x: -x[0]),
                         jump_set=Sublevel(lambda x: x[0]) & Sublevel(lambda x: x[1]) & Sublevel(lambda x: x[2] - 0.5))
        stop = solve(H, [1.0, 0.0, 0.0], (0.0, 10.0))
        assert stop.termination is TC.ZENO
        done = solve(H, [1.0, 0.0, 0.0], (0.0, 10.0), on_zeno=lambda x, t, j: np.array([0.0, 0.0, 1.0]))
        assert done.termination is TC.T_END and done.t_final == 10.0
        assert done.jump_labels[-1] == "zeno completion"
        k = done.jump_indices[-1]
        assert done.t[k] == pytest.approx(bouncing_ball.zeno_time(lam=0.8), rel=1e-9)
        assert np.allclose(done.x_final, [0.0, 0.0, 1.0])
        check_time_domain(done)

    def test_jump_labels_name_the_atom(self):
        sol = solve(bouncing_ball.system(), [1.0, 0.0], (0.0, 2.0))
        assert sol.jump_labels[0] == "h<=0 & v<=0" and len(sol.jump_labels) == sol.jump_count


class TestCompositeLabels:
    def test_which_subsystem_jumped(self):
        from hybrid.composite import connect, linear_system, memoryless, zero_order_hold
        plant = linear_system([[0.0]], [[1.0]], [[1.0]], name="plant")
        zoh = zero_order_hold(0.5, 1, name="zoh")
        ctrl = memoryless(lambda u: -u, 1, 1, name="ctrl")
        loop = connect([plant, zoh, ctrl], {"zoh.u": "plant.y", "ctrl.u": "zoh.y", "plant.u": "ctrl.y"})
        sol = solve(loop, loop.initial_state(plant=[1.0], zoh=[0.0, 0.5]), (0.0, 2.0))
        assert sol.jump_labels == ("zoh",) * 4


# ---------------------------------------------------------------------------------------------
# properties
# ---------------------------------------------------------------------------------------------
@st.composite
def ball_like(draw):
    lam = draw(st.floats(0.5, 0.9))
    gamma = draw(st.floats(1.0, 20.0))
    h0 = draw(st.floats(0.1, 5.0))
    return lam, gamma, h0


@settings(max_examples=15, deadline=None)
@given(p=ball_like())
def test_shift_of_time_keeps_jump_count_and_cause(p):
    lam, gamma, h0 = p
    H = bouncing_ball.system(gamma, lam)
    a = solve(H, [h0, 0.0], (0.0, 200.0))
    b = solve(H, [h0, 0.0], (1e6, 1e6 + 200.0))
    assert a.termination is TC.ZENO and (a.termination, a.jump_count) == (b.termination, b.jump_count)
    tz = bouncing_ball.zeno_time(h0, gamma, lam)
    assert a.zeno_time == pytest.approx(tz, rel=1e-6) and b.zeno_time - 1e6 == pytest.approx(tz, rel=1e-5)


@settings(max_examples=15, deadline=None)
@given(period=st.floats(1e-3, 10.0), n=st.integers(5, 60), horizon=st.sampled_from([1.0, 1e3, 1e9, math.inf]))
def test_horizon_does_not_change_the_solution(period, n, horizon):
    H = timer(period)
    base = solve(H, [0.0], (0.0, max(horizon, 1.0) if horizon != math.inf else math.inf), j_max=n)
    ref = solve(H, [0.0], (0.0, period * (n + 0.5)), j_max=n)
    if base.termination is TC.J_END:
        assert base.jump_count == ref.jump_count == n
        assert np.allclose(base.jump_times, ref.jump_times, rtol=1e-12, atol=0)
    else:                       # a short horizon: T_END, the jumps before it identical
        assert base.termination is TC.T_END
        assert np.allclose(base.jump_times, ref.jump_times[:base.jump_count], rtol=1e-12, atol=0)


finite = st.floats(-2.0, 2.0, allow_nan=False)
bad_value = st.sampled_from([math.nan, math.inf, -math.inf])


@st.composite
def poisoned_system(draw):
    """A random linear hybrid system whose flow or jump map returns NaN/inf past a random threshold."""
    A = np.array([[draw(finite), draw(finite)], [draw(finite), draw(finite)]])
    b = np.array([draw(finite), draw(finite)])
    a = np.array([draw(finite), draw(finite)]) + np.array([0.1, 0.0])
    c = draw(finite)
    where = draw(st.sampled_from(["flow", "jump", "none"]))
    bad, cut = draw(bad_value), draw(st.floats(0.0, 3.0))
    rho = draw(st.floats(-1.0, 1.0))

    def f(x):
        if where == "flow" and abs(x[0]) > cut:
            return np.array([bad, 0.0])
        return A @ x + b

    def g(x):
        if where == "jump" and abs(x[1]) > cut:
            return np.array([0.0, bad])
        return rho * x

    S = Sublevel(lambda x: a @ x - c)
    C, D = (S, ~S) if draw(st.booleans()) else (everywhere, ~S)
    return HybridSystem(f, g, flow_set=C, jump_set=D)


@settings(max_examples=40, deadline=None)
@given(H=poisoned_system(), x0=st.tuples(finite, finite), horizon=st.sampled_from([5.0, math.inf]))
def test_every_run_ends_with_a_stated_cause(H, x0, horizon):
    try:
        sol = solve(H, list(x0), (0.0, horizon), j_max=300, max_steps=5000)
    except ValueError as exc:         # a bad value at x0 is named at once
        assert "non-finite" in str(exc)
        return
    assert isinstance(sol.termination, TC) and sol.message
    assert sol.nsteps <= 5000
    if sol.termination in (TC.NONFINITE, TC.BLOWUP, TC.STALL, TC.ZENO):
        assert "t=" in sol.message
    check_time_domain(sol)


class TestSeeingIt:
    def test_axes_carry_units_and_jumps_their_subsystem(self):
        import matplotlib
        matplotlib.use("Agg")
        from matplotlib.figure import Figure

        from hybrid.composite import connect, linear_system, memoryless, zero_order_hold
        from hybrid.plotting import plot_flows, plot_time_domain
        b = bouncing_ball.system()
        H = HybridSystem(b.flow_map, b.jump_map, b.flow_set, b.jump_set, state_names=("height", "velocity"),
                         state_units=("m", "m/s"), time_unit="s")
        sol = solve(H, [1.0, 0.0], (0.0, 2.0))
        ax = Figure().subplots()
        plot_flows(sol, states=[0], ax=ax)
        assert ax.get_ylabel() == "height [m]" and ax.get_xlabel() == "t [s]"
        with pytest.raises(ValueError, match="state_units"):
            HybridSystem(b.flow_map, b.jump_map, state_names=("h", "v"), state_units=("m",))

        plant = linear_system([[0.0]], [[1.0]], [[1.0]], name="plant")
        zoh = zero_order_hold(0.5, 1, name="zoh")
        ctrl = memoryless(lambda u: -u, 1, 1, name="ctrl")
        loop = connect([plant, zoh, ctrl], {"zoh.u": "plant.y", "ctrl.u": "zoh.y", "plant.u": "ctrl.y"})
        sol = solve(loop, loop.initial_state(plant=[1.0], zoh=[0.0, 0.5]), (0.0, 2.0))
        ax = plot_time_domain(sol, ax=Figure().subplots())
        gids = [c.get_gid() for c in ax.collections]
        assert "jumps:zoh" in gids
        assert any("zoh (4 jumps)" in t.get_text() for t in ax.get_legend().get_texts())


def test_absurd_state_magnitude_is_refused_at_once():
    # docking run with start.pose=[-1e300, 0, 0] used to loop inside the ODE step
    with pytest.raises(ValueError, match="x0 has a component of magnitude"):
        solve(HybridSystem(lambda x: -x, lambda x: x), [-1e300, 0.0], (0.0, 1.0))


def test_nan_trial_state_inside_a_step_ends_the_run():
    # f finite, but its stages overflow: the step's trial state is inf -> NONFINITE, not a hang
    H = HybridSystem(lambda x: np.array([1e300 * (1.0 + x[0] ** 2)]), lambda x: x)
    sol = solve(H, [0.0], (0.0, 1.0))
    assert sol.termination in (TC.NONFINITE, TC.BLOWUP, TC.STALL), sol.message


@pytest.mark.parametrize("which", ["jump_set", "flow_set"])
def test_a_guard_that_returns_nan_during_a_flow_ends_nonfinite_naming_it(which):
    # NaN compared false both ways: the flow went on as if inside, and D was crossed unseen
    nan_after = lambda g: (lambda x: np.nan if x[0] > 0.5 else g(x))     # noqa: E731
    if which == "jump_set":
        H = HybridSystem(lambda x: np.array([1.0]), lambda x: x - 10,
                         jump_set=Sublevel(nan_after(lambda x: 2.0 - x[0])))
    else:
        H = HybridSystem(lambda x: np.array([1.0]), lambda x: x - 10,
                         flow_set=Sublevel(nan_after(lambda x: x[0] - 2.0)), jump_set=Sublevel(lambda x: 5 - x[0]))
    sol = solve(H, [0.0], (0.0, 5.0))
    assert sol.termination is TC.NONFINITE and sol.jump_count == 0
    assert f"the {which} guard returned nan at t=" in sol.message and sol.t_final <= 0.5


@pytest.mark.parametrize("which, d_at", [("jump_set", 1.0), ("flow_set", 1.0), ("flow_set", 5.0)])
def test_a_guard_that_is_nan_only_where_the_event_is_located_ends_nonfinite(which, d_at):
    # the scan samples are numbers; the located crossing lies in the NaN band: the jump was taken
    # from a point where the guard is NaN (at x = 0.9999), neither in D nor out of it, and a flow
    # through C's NaN band reached D (at 1) or left C (D at 5) as if it had been in C
    band = lambda g, lo, hi: (lambda x: np.nan if lo < x[0] <= hi else g(x))     # noqa: E731
    if which == "jump_set":
        H = HybridSystem(lambda x: np.array([1.0]), lambda x: x - 10,
                         jump_set=Sublevel(band(lambda x: d_at - x[0], 0.9999, 1.0)))
    else:
        H = HybridSystem(lambda x: np.array([1.0]), lambda x: x - 10,
                         flow_set=Sublevel(band(lambda x: x[0] - 1.0, 0.9999, 1.0)),
                         jump_set=Sublevel(lambda x: d_at - x[0]))
    sol = solve(H, [0.0], (0.0, 3.0))
    assert sol.termination is TC.NONFINITE and sol.jump_count == 0, sol.message
    assert f"the {which} guard returned nan at t=" in sol.message
    named = H.jump_set if which == "jump_set" else H.flow_set
    assert sol.t_final < 0.9999 and np.isfinite(named.value(sol.x_final, sol.t_final, 0))


def test_a_nan_grazing_search_ends_nonfinite():
    # D = {(x - 1)^2 <= 0} is touched at x = 1, where the guard is NaN: the graze search met it
    # (it had taken NaN for "no touch" and flowed on past the touch)
    H = HybridSystem(lambda x: np.array([1.0]), lambda x: x - 10,
                     jump_set=Sublevel(lambda x: np.nan if abs(x[0] - 1.0) < 1e-7 else (x[0] - 1.0) ** 2))
    sol = solve(H, [0.0], (0.0, 3.0))
    assert sol.termination is TC.NONFINITE and "the jump_set guard returned nan" in sol.message
    assert 0.5 < sol.t_final < 1.0


@pytest.mark.parametrize("dense", [True, False])
def test_a_nan_guard_keeps_the_steps_valid_samples_and_dense_output(dense):
    # the step from 0.1111 to 1.1111 is scanned at 0.3111 (guard a number) then 0.5111 (NaN): the run
    # ended at the step's start and dropped the segment's whole dense output
    H = HybridSystem(lambda x: np.array([1.0]), lambda x: x - 10,
                     jump_set=Sublevel(lambda x: np.nan if x[0] > 0.5 else 2.0 - x[0]))
    sol = solve(H, [0.0], (0.0, 5.0), dense_output=dense)
    assert sol.termination is TC.NONFINITE
    assert 0.3 < sol.t_final <= 0.5 and sol.t[-2] < sol.t_final
    seg = sol.segments[-1]
    assert (seg.dense is not None) is dense
    if dense:
        assert seg(sol.t_final) == pytest.approx(sol.x_final, abs=1e-12)
        assert seg(0.5 * sol.t_final) == pytest.approx([0.5 * sol.t_final], abs=1e-9)


def test_clear_errors_for_none_state_none_return_and_negative_j0():
    H = HybridSystem(lambda x: None, lambda x: x, jump_set=Sublevel(lambda x: 1 - x[0]))
    with pytest.raises(TypeError, match="flow_map must return an array of 1 numbers.*returned None"):
        solve(H, [0.0], (0.0, 1.0))
    G = HybridSystem(lambda x: np.array([1.0]), lambda x: x, jump_set=Sublevel(lambda x: 1 - x[0]))
    with pytest.raises(ValueError, match="x0 must be a sequence of numbers, got None"):
        solve(G, None, (0.0, 1.0))
    with pytest.raises(ValueError, match="j0 must be >= 0"):
        solve(G, [0.0], (0.0, 1.0), j0=-1)


def test_an_unbounded_horizon_that_nothing_ends_says_time_overflowed_without_warnings():
    # x' = 1 on t_span=(0, inf): scipy's step grows tenfold a step until its update overflows;
    # that spilled RuntimeWarnings and ended "trial time or state became non-finite (t=inf)"
    H = HybridSystem(lambda x: np.array([1.0]), lambda x: x)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sol = solve(H, [1.0], (0.0, math.inf))
    assert sol.termination is TC.NONFINITE and "time overflowed the float range" in sol.message
    assert sol.nsteps < 1000 and math.isfinite(sol.t_final) and sol.t_final > 1e300


def _paired_flows(shrink):
    """Flows L, L, shrink(L), shrink(L), ...: (tau, L, p), tau' = 1, a jump at tau >= L shrinks L
    every second time (two subsystems that jump in turn)."""
    return HybridSystem(lambda x: np.array([1.0, 0.0, 0.0]),
                        lambda x: np.array([0.0, shrink(x[1]) if x[2] > 0.5 else x[1], 1.0 - x[2]]),
                        jump_set=Sublevel(lambda x: x[1] - x[0]))


@pytest.mark.parametrize("lam", [0.8, 0.5])
def test_flows_that_shrink_in_pairs_are_an_accumulation(lam):
    # every equal pair broke the run of shrinking flows: lam = 0.8 ended only by the burst rule,
    # 5268 jumps in ("a burst of 5000 instantaneous jumps did not end")
    sol = solve(_paired_flows(lambda L: lam * L), [0.0, 1.0, 0.0], (0.0, 50.0))
    assert sol.termination is TC.ZENO and "contracting in pairs" in sol.message
    assert sol.jump_count < 200
    assert sol.zeno_time == pytest.approx(2.0 / (1.0 - lam), rel=1e-9)


def test_flows_that_shrink_in_pairs_like_1_over_k_are_not_zeno():
    # L_k = 1/k in pairs: the flows sum to infinity, no accumulation
    sol = solve(_paired_flows(lambda L: L / (1.0 + L)), [0.0, 1.0, 0.0], (0.0, 9.0))
    assert sol.termination is TC.T_END and sol.jump_count > 80


def test_a_slow_run_of_pairs_that_ends_in_a_few_short_flows_is_not_zeno():
    # the ferry's last bounces at a quay: pairs (4.5, 0.045) shrinking by 0.9 a pair, then 0.008,
    # 8.5e-5, 1e-6, then the contact rests (no more jumps); read over the last 8 pairs the collapse
    # looked like an accumulation at ratio 0.28 a pair, and the ferry run ended ZENO
    seq = [v for i in range(18) for v in (4.5 * 0.9 ** i, 0.045 * 0.9 ** i)] + [0.008, 8.5e-5, 1e-6, 1e9]
    H = HybridSystem(lambda x: np.array([1.0, 0.0, 0.0]),
                     lambda x: np.array([0.0, seq[min(int(x[2]) + 1, len(seq) - 1)], x[2] + 1.0]),
                     jump_set=Sublevel(lambda x: x[1] - x[0]))
    sol = solve(H, [0.0, seq[0], 0.0], (0.0, 200.0))
    assert sol.termination is TC.T_END and sol.jump_count == len(seq) - 1, sol.message


@settings(max_examples=15, deadline=None)
@given(lam=st.floats(0.3, 0.9), L0=st.floats(0.1, 10.0))
def test_paired_accumulation_is_found_at_its_zeno_time_whatever_the_start_time(lam, L0):
    # flows L0, L0, lam L0, lam L0, ...: t* = 2 L0 / (1 - lam) after the start, from t = 0 or 1e6.
    # L0 >= 0.1: at t = 1e6 a shorter accumulation (lam 0.75, L0 0.0156: 0.125 s) shrinks by less
    # than 64 spacings of t a pair before its trend is read, and only the burst rule ends it
    # (docs/hybrid.md, Known limits)
    H = _paired_flows(lambda L: lam * L)
    tz = 2.0 * L0 / (1.0 - lam)
    a = solve(H, [0.0, L0, 0.0], (0.0, 10 * tz))
    b = solve(H, [0.0, L0, 0.0], (1e6, 1e6 + 10 * tz))
    assert a.termination is TC.ZENO and "in pairs" in a.message
    assert (b.termination, b.jump_count) == (a.termination, a.jump_count)
    assert a.zeno_time == pytest.approx(tz, rel=1e-6) and b.zeno_time - 1e6 == pytest.approx(tz, rel=1e-5)
