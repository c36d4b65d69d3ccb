"""Semantics of hybrid.solve: events, restarts, priorities, terminations, validation."""

import collections
import math

import numpy as np
import pytest
from scipy.integrate import DOP853, RK23, RK45

import hybrid.solver
from hybrid import HybridSystem, TerminationCause, solve
from hybrid.sets import Sublevel, Superlevel, everywhere, nowhere
from hybrid.testing import check_solution


def ball(D):
    return HybridSystem(lambda x: np.array([x[1], -9.81]), lambda x: np.array([0.0, -0.8 * x[1]]),
                        flow_set=Superlevel(lambda x: x[0]), jump_set=D)


class TestRestart:
    def test_single_atom_jump_set_does_not_retrigger(self):
        # D = {h <= 0} alone: after the bounce h = 0 still, but the ball moves up and must not jump again
        H = ball(Sublevel(lambda x: x[0]))
        sol = solve(H, [1.0, 0.0], (0.0, 2.0), rtol=1e-10, atol=1e-12)
        assert sol.termination is TerminationCause.T_END
        t1 = math.sqrt(2 / 9.81)
        expected = [t1, t1 + 1.6 * t1, t1 + 1.6 * t1 + 1.28 * t1]
        assert sol.jump_count == 3
        assert np.allclose(sol.jump_times, expected, rtol=1e-9)
        assert np.all(sol.flow_lengths[1:-1] > 0.1)

    def test_jump_happens_because_event_fired_not_by_membership(self):
        # a timer whose located events may sit an ulp on either side; set_tol tiny
        H = HybridSystem(lambda x: np.array([1.0]), lambda x: np.array([0.0]),
                         flow_set=Sublevel(lambda x: x[0] - 0.3), jump_set=Sublevel(lambda x: 0.3 - x[0]))
        sol = solve(H, [0.0], (0.0, 29.95), set_tol=1e-300)
        assert sol.termination is TerminationCause.T_END
        assert sol.jump_count == 99
        assert np.max(np.abs(np.diff(sol.jump_times) - 0.3)) < 1e-12

    def test_restart_inside_d_jumps_again(self):
        # g lands strictly inside D: consecutive jumps at one time
        H = HybridSystem(lambda x: np.array([0.0]), lambda x: x - 1.0,
                         flow_set=everywhere, jump_set=Superlevel(lambda x: x[0] - 0.5))
        sol = solve(H, [3.0], (0.0, 1.0))
        assert sol.jump_count == 3 and np.all(sol.jump_times == 0.0)
        assert sol.x_final[0] == 0.0

    def test_leave_c_at_once_outside_d_terminates(self):
        H = HybridSystem(lambda x: np.array([1.0]), lambda x: x,
                         flow_set=Sublevel(lambda x: x[0]), jump_set=nowhere)
        sol = solve(H, [0.0], (0.0, 1.0))
        assert sol.termination is TerminationCause.NOT_IN_C_OR_D
        assert "at once" in sol.message and sol.t_final == 0.0


class TestJumpBookkeeping:
    def test_guard_values_known_at_a_jump_are_not_evaluated_again(self):
        # D's guard at the located pre-jump state: by the location and the jump's label only (not
        # again for the next decision, which is "jump"); at the post-jump state once, for the
        # decision and the next flow's grazing check both
        seen = collections.Counter()

        def h(x):
            seen[np.asarray(x).tobytes()] += 1
            return x[0]

        sol = solve(ball(Sublevel(h) & Sublevel(lambda x: x[1])), [1.0, 0.0], (0.0, 3.0))
        assert sol.jump_count == 6 and sol.termination is TerminationCause.T_END
        assert [seen[x.tobytes()] for x in sol.pre_jump_states] == [2] * 6
        assert [seen[x.tobytes()] for x in sol.post_jump_states] == [1] * 6

    @pytest.mark.parametrize("cls", [RK23, RK45, DOP853])
    def test_a_restarted_solver_steps_as_a_new_one(self, cls):
        # hybrid.solver._restart assumes what a step of scipy's explicit RK solvers reads: a new
        # scipy release that keeps more state would fail here
        def vdp(t, y):
            return np.array([y[1], 5.0 * (1.0 - y[0] ** 2) * y[1] - y[0]])

        opts = dict(rtol=1e-6, atol=1e-9, max_step=0.5)
        used = cls(vdp, 0.0, np.array([2.0, 0.0]), 20.0, **opts)
        for _ in range(7):
            used.step()
        t0, y0, h = 3.0, np.array([-1.0, 0.5]), 0.05
        new = cls(vdp, t0, y0, 20.0, first_step=h, **opts)
        hybrid.solver._restart(used, vdp, t0, y0, h)
        for _ in range(12):
            new.step()
            used.step()
            assert (new.t, new.t_old, new.h_abs, new.status) == (used.t, used.t_old, used.h_abs, used.status)
            assert new.y.tobytes() == used.y.tobytes()
            s = np.linspace(new.t_old, new.t, 5)
            assert new.dense_output()(s).tobytes() == used.dense_output()(s).tobytes()

    def test_flows_after_jumps_restart_the_solver_bit_for_bit(self, monkeypatch):
        # only scipy's own explicit RK classes are restarted: a subclass is built anew for every flow
        class Fresh(RK45):
            pass

        restarts = []
        restart = hybrid.solver._restart
        monkeypatch.setattr(hybrid.solver, "_restart", lambda *a: restarts.append(a[2]) or restart(*a))
        H = ball(Sublevel(lambda x: x[0]) & Sublevel(lambda x: x[1]))
        a = solve(H, [1.0, 0.0], (0.0, 3.0))
        assert len(restarts) == a.jump_count == 6
        b = solve(H, [1.0, 0.0], (0.0, 3.0), method=Fresh)
        assert len(restarts) == 6
        assert a.t.tobytes() == b.t.tobytes() and a.x.tobytes() == b.x.tobytes()
        assert (a.nfev, a.nsteps) == (b.nfev, b.nsteps)
        # a solver holding state _restart does not know of (a newer scipy) is not restarted either
        monkeypatch.setattr(hybrid.solver, "_RK_STATE", hybrid.solver._RK_STATE - {"y_old"})
        c = solve(H, [1.0, 0.0], (0.0, 3.0))
        assert len(restarts) == 6
        assert a.t.tobytes() == c.t.tobytes() and a.x.tobytes() == c.x.tobytes()
        monkeypatch.undo()
        # ... nor one whose steps make state it does not know of
        monkeypatch.setattr(hybrid.solver, "_restart", lambda *a: restarts.append(a[2]) or restart(*a))
        step = RK45._step_impl

        def step_keeping_more(self):
            out = step(self)
            self.more_state = self.h_abs
            return out
        monkeypatch.setattr(RK45, "_step_impl", step_keeping_more)
        d = solve(H, [1.0, 0.0], (0.0, 3.0))
        assert len(restarts) == 6 and d.jump_count == 6
        assert a.t.tobytes() == d.t.tobytes() and a.x.tobytes() == d.x.tobytes()

    @pytest.mark.parametrize("cls", [RK23, RK45, DOP853])
    def test_the_known_solver_state_is_scipys(self, cls):
        # _restart resets a scipy RK solver's state; it must know every attribute scipy keeps
        s = cls(lambda t, y: -y, 0.0, np.ones(2), 1.0)
        s.step()
        assert set(vars(s)) <= hybrid.solver._RK_STATE


class TestEvents:
    def test_two_crossings_in_one_default_step_are_found(self):
        # x' = 1: RK45's error estimate is zero, its steps grow tenfold to [1.11, 11.1];
        # D = {4 <= x <= 6} is entered and left inside that one step.
        H = HybridSystem(lambda x: np.array([1.0, 0.0]), lambda x: np.array([x[0], 1.0]),
                         flow_set=everywhere,
                         jump_set=Sublevel(lambda x: abs(x[0] - 5.0) - 1.0) & Sublevel(lambda x: x[1] - 0.5))
        blind = solve(H, [0.0, 0.0], (0.0, 20.0), event_scan=0)
        assert blind.jump_count == 0                       # step-end checks alone miss it
        assert any(a < 4 and b > 6 for a, b in zip(blind.t[:-1], blind.t[1:]))
        sol = solve(H, [0.0, 0.0], (0.0, 20.0))
        assert sol.jump_count == 1
        assert sol.jump_times[0] == pytest.approx(4.0, abs=1e-12)
        bounded = solve(H, [0.0, 0.0], (0.0, 20.0), event_scan=0, max_step=0.5)
        assert bounded.jump_times[0] == pytest.approx(4.0, abs=1e-12)

    def test_leaving_c_located_exactly(self):
        H = HybridSystem(lambda x: np.array([x[1], -1.0]), lambda x: x,
                         flow_set=Sublevel(lambda x: -x[0]), jump_set=nowhere)
        sol = solve(H, [0.0, 1.0], (0.0, 5.0), rtol=1e-10, atol=1e-12)
        assert sol.termination is TerminationCause.NOT_IN_C_OR_D
        assert sol.t_final == pytest.approx(2.0, rel=1e-12)

    def test_flow_priority_flows_through_d_and_jumps_when_leaving_c(self):
        # x' = 1, C = {x <= 2}, D = {x >= 1}: flow priority stays in C∩D until x = 2
        H = HybridSystem(lambda x: np.array([1.0]), lambda x: np.array([0.0]),
                         flow_set=Sublevel(lambda x: x[0] - 2.0), jump_set=Superlevel(lambda x: x[0] - 1.0))
        fl = solve(H, [0.0], (0.0, 5.0), priority="flow")
        assert np.allclose(fl.jump_times, [2.0, 4.0], atol=1e-12)
        jp = solve(H, [0.0], (0.0, 5.0), priority="jump")
        assert np.allclose(jp.jump_times, [1.0, 2.0, 3.0, 4.0, 5.0][:jp.jump_count], atol=1e-12)
        assert jp.jump_count >= 4
        check_solution(jp, H, priority="jump")
        check_solution(fl, H, priority="flow")

    def test_time_and_j_dependent_maps(self):
        # f(x, t) = cos t; g(x, t, j) adds j; D = {t >= j + 1}: jumps at t = 1, 2, 3
        H = HybridSystem(lambda x, t: np.array([math.cos(t)]), lambda x, t, j: x + j,
                         flow_set=everywhere, jump_set=Sublevel(lambda x, t, j: (j + 1) - t))
        sol = solve(H, [0.0], (0.0, 3.5), rtol=1e-10, atol=1e-12)
        assert np.allclose(sol.jump_times, [1.0, 2.0, 3.0], atol=1e-12)
        assert sol.x_final[0] == pytest.approx(math.sin(3.5) + 0 + 1 + 2, abs=1e-8)


class TestTermination:
    def test_blowup(self):
        H = HybridSystem(lambda x: x ** 2, lambda x: x, flow_set=everywhere, jump_set=nowhere)
        sol = solve(H, [1.0], (0.0, 2.0))
        assert sol.termination in (TerminationCause.BLOWUP, TerminationCause.SOLVER_FAILED)
        assert sol.t_final < 1.0 + 1e-3
        assert not sol.success

    def test_nan_from_jump_is_blowup(self):
        H = HybridSystem(lambda x: np.array([1.0]), lambda x: np.array([np.nan]),
                         flow_set=Sublevel(lambda x: x[0] - 1), jump_set=Superlevel(lambda x: x[0] - 1))
        sol = solve(H, [0.0], (0.0, 5.0))
        assert sol.termination is TerminationCause.NONFINITE and "non-finite" in sol.message

    def test_solver_failure_keeps_scipy_message(self):
        # finite-time singularity of a stiff-ish system with a tiny max step: the solver gives up
        H = HybridSystem(lambda x: np.array([1.0 / (1.0 - x[0]) ** 3]), lambda x: x,
                         flow_set=everywhere, jump_set=nowhere)
        # x = 1 - (1 - 4t)^(1/4): x stays finite (-> 1) while f -> inf at t = 1/4: not an escape
        sol = solve(H, [0.0], (0.0, 1.0), rtol=1e-12, atol=1e-14)
        assert sol.termination is TerminationCause.STALL
        assert "step size" in sol.message.lower() and sol.t_final == pytest.approx(0.25, abs=1e-6)

    def test_not_in_c_or_d_at_start(self):
        H = HybridSystem(lambda x: x, lambda x: x, flow_set=Sublevel(lambda x: x[0]), jump_set=nowhere)
        sol = solve(H, [1.0], (0.0, 1.0))
        assert sol.termination is TerminationCause.NOT_IN_C_OR_D and "neither" in sol.message

    def test_chattering_jumps_end_in_zeno_not_a_hang(self):
        # g maps D into D forever (x -> -x... both in D): chattering at one instant
        H = HybridSystem(lambda x: np.array([0.0]), lambda x: -x,
                         flow_set=everywhere, jump_set=everywhere)
        sol = solve(H, [1.0], (0.0, 1.0), zeno_jumps=20)
        assert sol.termination is TerminationCause.ZENO and sol.jump_count == 20

    def test_j_end(self):
        H = HybridSystem(lambda x: np.array([1.0]), lambda x: np.array([0.0]),
                         flow_set=Sublevel(lambda x: x[0] - 1), jump_set=Superlevel(lambda x: x[0] - 1))
        sol = solve(H, [0.0], (0.0, 100.0), j_max=3)
        assert sol.termination is TerminationCause.J_END and sol.jump_count == 3 and sol.t_final == pytest.approx(3.0)


class TestSolution:
    def setup_method(self):
        self.H = HybridSystem(lambda x: np.array([1.0]), lambda x: np.array([0.0]),
                              flow_set=Sublevel(lambda x: x[0] - 1), jump_set=Superlevel(lambda x: x[0] - 1))

    def test_flow_lengths_with_nonzero_t0(self):
        sol = solve(self.H, [0.25], (10.0, 12.5))
        assert np.allclose(sol.jump_times, [10.75, 11.75], atol=1e-12)
        assert np.allclose(sol.flow_lengths, [0.75, 1.0, 0.75], atol=1e-12)
        assert sol.flow_lengths.sum() == pytest.approx(2.5)

    def test_jump_is_two_samples_at_one_time(self):
        sol = solve(self.H, [0.0], (0.0, 2.5))
        for k in sol.jump_indices:
            assert sol.t[k] == sol.t[k - 1] and sol.j[k] == sol.j[k - 1] + 1
        assert sol.x[sol.jump_indices[0], 0] == 0.0

    def test_immutable(self):
        sol = solve(self.H, [0.0], (0.0, 2.5))
        with pytest.raises(ValueError):
            sol.x[0, 0] = 5.0
        with pytest.raises(AttributeError):
            sol.t = None
        with pytest.raises(ValueError):
            sol.jump_times[0] = 1.0

    def test_interpolation_and_slicing(self):
        sol = solve(self.H, [0.0], (0.0, 2.5), rtol=1e-10, atol=1e-12)
        assert sol.interpolate(0.5, 0)[0] == pytest.approx(0.5)
        assert sol.interpolate(1.5, 1)[0] == pytest.approx(0.5)
        assert sol.interpolate(1.0, 0)[0] == pytest.approx(1.0)      # before the jump
        assert sol.interpolate(1.0)[0] == pytest.approx(0.0)         # after all jumps at t
        t, x = sol.select(2)
        assert t[0] == pytest.approx(2.0) and x[0, 0] == 0.0
        assert sol[1].length == pytest.approx(1.0)
        with pytest.raises(ValueError, match="outside"):
            sol.interpolate(1.5, 0)
        with pytest.raises(IndexError):
            sol.segment(7)


class TestValidation:
    def test_boolean_indicator_refused(self):
        with pytest.raises(TypeError, match="signed guard"):
            HybridSystem(lambda x: x, lambda x: x, flow_set=lambda x: x[0] >= 0)

    @pytest.mark.parametrize("kw, match", [
        (dict(priority="jumps"), "priority"), (dict(method="Euler"), "method"), (dict(rtol=-1), "rtol"),
        (dict(max_step=0), "max_step"), (dict(event_scan=-1), "event_scan"), (dict(zeno_jumps=1), "zeno_jumps"),
    ])
    def test_bad_options(self, kw, match):
        H = ball(Sublevel(lambda x: x[0]))
        with pytest.raises(ValueError, match=match):
            solve(H, [1.0, 0.0], (0.0, 1.0), **kw)

    def test_dimension_checks(self):
        H = HybridSystem(lambda x: x, lambda x: x, state_names=("a", "b"))
        with pytest.raises(ValueError, match="dimension 2"):
            solve(H, [1.0, 2.0, 3.0], (0.0, 1.0))
        with pytest.raises(ValueError, match="t_span"):
            solve(H, [1.0, 2.0], (1.0, 0.0))
        H2 = HybridSystem(lambda x: np.zeros(3), lambda x: x)
        with pytest.raises(ValueError, match="flow_map returned shape"):
            solve(H2, [1.0, 2.0], (0.0, 1.0))
        with pytest.raises(ValueError, match="unique"):
            HybridSystem(lambda x: x, lambda x: x, state_names=("a", "a"))

    @pytest.mark.parametrize("method", ["RK23", "RK45", "DOP853", "Radau", "BDF", "LSODA"])
    def test_every_method(self, method):
        H = ball(Sublevel(lambda x: x[0]) & Sublevel(lambda x: x[1]))
        sol = solve(H, [1.0, 0.0], (0.0, 1.5), method=method, rtol=1e-9, atol=1e-11)
        assert sol.jump_times[0] == pytest.approx(math.sqrt(2 / 9.81), rel=1e-6)


# -- event_locate: Dekker's rule as an option ------------------------------------------------------------

def _sampled_data(T=1e-3):
    """x' = u, u <- -x every T (a timer x[2]): the guard of every event is linear in t."""
    return HybridSystem(lambda x: np.array([x[1], 0.0, 1.0]), lambda x: np.array([x[0], -x[0], 0.0]),
                        flow_set=Sublevel(lambda x: x[2] - T), jump_set=Sublevel(lambda x: T - x[2]))


def _counted(system):
    """The system with its jump guard counting its calls (in calls[0])."""
    calls = [0]
    h = system.jump_set.guard()

    def guard(x, t, j):
        calls[0] += 1
        return h(x, t, j)
    return HybridSystem(system._f, system._g, flow_set=system.flow_set, jump_set=Sublevel(guard)), calls


def test_event_locate_dekker_closes_a_linear_crossing_in_a_few_evaluations():
    """On a timer guard Illinois creeps from one side (about 38 evaluations per location); Dekker's rule
    straddles the crossing once the secant has converged. Both give every jump at k T to the same
    accuracy, in the same number of jumps."""
    T, n = 1e-3, 400
    out = {}
    for loc in ("illinois", "dekker"):
        H, calls = _counted(_sampled_data(T))
        sol = solve(H, [1.0, -1.0, 0.0], (0.0, 1.0), n, max_step=T, event_locate=loc)
        assert sol.jump_count == n and sol.termination == TerminationCause.J_END
        err = np.max(np.abs(np.asarray(sol.jump_times) - T * np.arange(1, n + 1)))
        assert err < 1e-12
        out[loc] = calls[0] / n
    # guard calls per jump, the step's scan (5) included: about 8 against 48
    assert out["dekker"] < 12 and 4 * out["dekker"] < out["illinois"], out


def test_event_locate_dekker_keeps_the_location_contract():
    """A crossing of a guard linear in t at an irrational time: within two ulps of it, on the crossed
    side (the guard there <= 0), with either locator."""
    T = math.pi / 7
    H = HybridSystem(lambda x: np.array([1.0]), lambda x: np.array([0.0]), jump_set=Sublevel(lambda x: T - x[0]))
    for loc in ("illinois", "dekker"):
        sol = solve(H, [0.0], (0.0, 1.0), 1, max_step=0.3, event_locate=loc)
        (tj,) = sol.jump_times
        x_minus = sol.x[np.flatnonzero(np.diff(sol.j))[0]]
        assert abs(tj - T) <= 2 * math.ulp(T) and T - x_minus[0] <= 0.0, (loc, tj - T)


def test_event_locate_default_is_illinois_bit_for_bit():
    from hybrid.examples import bouncing_ball
    H = bouncing_ball.system(9.81, 0.9)
    a = solve(H, [1.0, 0.0], (0.0, 5.0), 30, rtol=1e-9, atol=1e-12)
    b = solve(H, [1.0, 0.0], (0.0, 5.0), 30, rtol=1e-9, atol=1e-12, event_locate="illinois")
    c = solve(H, [1.0, 0.0], (0.0, 5.0), 30, rtol=1e-9, atol=1e-12, event_locate="dekker")
    assert a.t.tobytes() == b.t.tobytes() and a.x.tobytes() == b.x.tobytes()
    assert a.jump_count == c.jump_count and np.allclose(a.jump_times, c.jump_times, rtol=1e-10, atol=0)


@pytest.mark.parametrize("bad", ["brent", "Dekker", None, 1])
def test_event_locate_refuses_other_values(bad):
    with pytest.raises(ValueError, match="event_locate must be one of 'illinois', 'dekker'"):
        solve(_sampled_data(), [1.0, -1.0, 0.0], (0.0, 0.01), 3, event_locate=bad)
