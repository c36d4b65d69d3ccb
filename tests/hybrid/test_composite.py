"""Tests for hybrid.composite: subsystems connected by name into one HybridSystem."""

import math
import pathlib
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

import hybrid
from hybrid import TerminationCause
from hybrid.composite import (AlgebraicLoopError, CompositeSystem, HybridSubsystem, WiringError, connect,
                              linear_system, memoryless, zero_order_hold)
from hybrid.sets import Sublevel, everywhere, nowhere

TIGHT = dict(rtol=1e-12, atol=1e-12)
DOCS = pathlib.Path(__file__).resolve().parents[2] / "docs" / "composite.md"


# ---------------------------------------------------------------------------------------------
# helpers

def sampled_loop(A, B, Cy, K, T):
    """Plant x' = A x + B u, y = Cy x; ZOH of y; static gain u = -K z."""
    plant = linear_system(A, B, Cy, name="plant")
    zoh = zero_order_hold(T, Cy.shape[0] if np.ndim(Cy) == 2 else 1, name="zoh")
    Km = np.atleast_2d(K)
    gain = memoryless(lambda z: -Km @ z, Km.shape[1], Km.shape[0], name="gain")
    loop = connect([plant, zoh, gain], {"zoh.u": "plant.y", "gain.u": "zoh.y", "plant.u": "gain.y"})
    return loop


def discretised(A, B, T):
    """Exact ZOH discretisation (Ad, Bd) from one matrix exponential."""
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = expm(M * T)
    return E[:n, :n], E[:n, n:]


def clock(name="clock"):
    """x' = 1, y = x; no jumps."""
    return HybridSubsystem(lambda x, u: np.ones(1), None, everywhere, nowhere, None, state_dim=1, name=name)


def counting_clock(calls):
    """A clock whose output appends to ``calls`` each time it is evaluated."""
    def out(x):
        calls.append(1)
        return x

    return HybridSubsystem(lambda x, u: np.ones(1), None, everywhere, nowhere, out, state_dim=1, output_dim=1,
                           name="clock")


# ---------------------------------------------------------------------------------------------

class TestHybridSubsystem:
    def test_defaults_and_names(self):
        s = HybridSubsystem(lambda x, u: -x, None, state_dim=2, input_dim=1, name="p")
        assert s.output_dim == 2 and s.state_names == ("x0", "x1") and s.input_names == ("u",)
        assert s.output_names == ("y0", "y1")
        np.testing.assert_array_equal(s.y([1.0, 2.0]), [1.0, 2.0])
        np.testing.assert_array_equal(s.jump([1.0, 2.0], [0.0]), [1.0, 2.0])   # no jump map: identity

    @pytest.mark.parametrize("sig, args", [
        (lambda x: x + 1, 1), (lambda x, u: x + u, 2), (lambda x, u, t: x + t, 3),
        (lambda x, u, t, j: x + j, 4)])
    def test_flow_signatures(self, sig, args):
        s = HybridSubsystem(sig, None, state_dim=1, input_dim=1, name="p")
        assert s.flow_arity == args
        assert s.flow(np.array([1.0]), np.array([2.0]), 3.0, 4).shape == (1,)

    def test_bad_name(self):
        with pytest.raises(ValueError, match="identifier"):
            HybridSubsystem(None, None, state_dim=1, name="my.plant")

    def test_output_needs_output_dim(self):
        with pytest.raises(ValueError, match="p: output_dim is required"):
            HybridSubsystem(None, None, everywhere, nowhere, lambda x: x[:1], state_dim=2, name="p")

    def test_flow_map_taking_too_many_arguments(self):
        with pytest.raises(TypeError, match=r"p: flow_map must take .*\(x, u, t, j\)"):
            HybridSubsystem(lambda x, u, t, j, k: x, None, state_dim=1, name="p")

    def test_stateless_cannot_jump(self):
        with pytest.raises(ValueError, match="cannot jump"):
            HybridSubsystem(None, None, everywhere, Sublevel(lambda x: 0.0), lambda x, u: u, state_dim=0,
                            input_dim=1, output_dim=1, feedthrough=True, name="m")

    def test_plain_function_as_set_refused(self):
        with pytest.raises(TypeError, match="p: jump_set must be a hybrid.sets.Set"):
            HybridSubsystem(None, None, everywhere, lambda x: x[0] > 0, state_dim=1, name="p")


class TestReadyMade:
    def test_linear_system_shapes(self):
        s = linear_system([[0, 1], [-1, 0]], [[0], [1]], [[1, 0]], name="osc")
        assert (s.state_dim, s.input_dim, s.output_dim, s.feedthrough) == (2, 1, 1, False)
        np.testing.assert_allclose(s.flow(np.array([1.0, 2.0]), np.array([3.0])), [2.0, 2.0])

    def test_linear_system_with_d_is_feedthrough(self):
        s = linear_system([[-1.0]], [[1.0]], [[1.0]], [[0.5]], name="lag")
        assert s.feedthrough
        np.testing.assert_allclose(s.y(np.array([2.0]), np.array([2.0])), [3.0])
        assert not linear_system([[-1.0]], [[1.0]], [[1.0]], [[0.0]]).feedthrough

    def test_linear_system_bad_c(self):
        with pytest.raises(ValueError, match="plant: C must have 2 columns"):
            linear_system(np.eye(2), np.ones((2, 1)), np.ones((1, 3)), name="plant")

    def test_zoh_bad_period(self):
        with pytest.raises(ValueError, match="period"):
            zero_order_hold(0.0, 1)

    def test_memoryless(self):
        m = memoryless(lambda u: 3 * u, 2, 2, name="k")
        assert m.state_dim == 0 and m.feedthrough
        np.testing.assert_array_equal(m.y(np.zeros(0), np.array([1.0, 2.0])), [3.0, 6.0])


class TestWiring:
    def parts(self):
        return [linear_system([[0.0]], [[1.0]], [[1.0]], name="plant"),
                memoryless(lambda u: -u, 1, 1, name="ctrl")]

    def test_dict_and_pair_forms_agree(self):
        a = connect(self.parts(), {"ctrl.u": "plant.y", "plant.u": "ctrl.y"})
        b = connect(self.parts(), [("plant.y", "ctrl.u"), ("ctrl.y", "plant.u")])
        x = np.array([2.0, 0.0, 0.0])
        np.testing.assert_array_equal(a.flow(x), b.flow(x))
        np.testing.assert_array_equal(a.flow(x), [-2.0, 0.0, 0.0])
        assert set(a.connections) == {("plant.y", "ctrl.u"), ("ctrl.y", "plant.u")}

    def test_unknown_subsystem(self):
        with pytest.raises(WiringError, match=r"'ctrl\.u'.*no subsystem named 'ctrl'.*plant"):
            connect([self.parts()[0]], {"ctrl.u": "plant.y"})

    def test_unknown_port(self):
        with pytest.raises(WiringError, match=r"'plant.z': plant has no output 'z'"):
            connect(self.parts(), {"ctrl.u": "plant.z", "plant.u": "ctrl.y"})

    def test_swapped_pair_is_explained(self):
        with pytest.raises(WiringError, match=r"'ctrl\.u' is an input of ctrl.*source must be an output"):
            connect(self.parts(), [("ctrl.u", "plant.y")])

    def test_wrong_width_names_both_ports(self):
        plant = linear_system(np.zeros((2, 2)), np.eye(2), np.eye(2), name="plant")
        ctrl = memoryless(lambda u: -u, 1, 1, name="ctrl")
        with pytest.raises(WiringError, match=r"plant\.y \(2 values\) cannot drive ctrl\.u \(1 value\)"):
            connect([plant, ctrl], {"ctrl.u": "plant.y", "plant.u": "ctrl.y"})

    def test_unconnected_input(self):
        with pytest.raises(WiringError, match=r"unconnected input: plant\.u\[0\] \(u\)"):
            connect(self.parts(), {"ctrl.u": "plant.y"})

    def test_input_driven_twice(self):
        with pytest.raises(WiringError, match=r"plant\.u\[0\] \(u\) is driven twice: by ctrl\.y and by plant\.y"):
            connect(self.parts(), [("ctrl.y", "plant.u"), ("plant.y", "plant.u"), ("plant.y", "ctrl.u")])

    def test_duplicate_names(self):
        with pytest.raises(WiringError, match="two subsystems are named 'ctrl'"):
            connect([memoryless(abs, 1, 1, name="ctrl"), memoryless(abs, 1, 1, name="ctrl")], {})

    def test_index_out_of_range(self):
        with pytest.raises(WiringError, match=r"plant\.y: index 3 is out of range for a port of 1 values"):
            connect(self.parts(), {"ctrl.u": "plant.y[3]", "plant.u": "ctrl.y"})

    def test_slices_and_named_components(self):
        # a 3-output plant; pick components by slice, by index and by name
        plant = HybridSubsystem(lambda x, u: u, None, everywhere, nowhere, None, state_dim=3, input_dim=3,
                                output_names=("a", "b", "c"), input_names=("p", "q", "r"), name="plant")
        swap = memoryless(lambda u: u[::-1].copy(), 2, 2, name="swap")
        loop = connect([plant, swap], [("plant.y[0:2]", "swap.u"), ("swap.y", "plant.u[1:]"),
                                       ("plant.c", "plant.p")])
        np.testing.assert_array_equal(loop.flow([1.0, 2.0, 3.0, 0, 0]), [3.0, 2.0, 1.0, 0.0, 0.0])
        assert loop.inputs([1.0, 2.0, 3.0, 0, 0])["plant"].tolist() == [3.0, 2.0, 1.0]

    def test_bad_endpoint_syntax(self):
        with pytest.raises(WiringError, match="cannot read connection endpoint 'plant'"):
            connect(self.parts(), {"plant": "ctrl.y"})

    def test_wrong_output_shape_named_at_solve(self):
        bad = HybridSubsystem(None, None, everywhere, nowhere, lambda x: float(x[0]), state_dim=1,
                              output_dim=1, name="sensor")
        sink = memoryless(lambda u: u, 1, 1, name="sink")
        loop = connect([bad, sink], {"sink.u": "sensor.y"})
        with pytest.raises(ValueError, match=r"sensor: output must return a numpy array of shape \(1,\)"):
            hybrid.solve(loop, loop.initial_state(sensor=[1.0]), (0, 1))


class TestAlgebraicLoops:
    def test_loop_is_named(self):
        gain = memoryless(lambda u: 2 * u, 1, 1, name="gain")
        add = memoryless(lambda u: u[:1] + u[1:], 2, 1, name="sum")
        plant = linear_system([[0.0]], [[1.0]], [[1.0]], name="plant")
        with pytest.raises(AlgebraicLoopError) as info:
            connect([gain, add, plant], {"gain.u": "sum.y", "sum.u[0]": "gain.y", "sum.u[1]": "plant.y",
                                         "plant.u": "gain.y"})
        assert str(info.value) == "algebraic loop: gain.y -> sum.u -> sum.y -> gain.u"

    def test_self_loop(self):
        with pytest.raises(AlgebraicLoopError, match=r"^algebraic loop: k\.y -> k\.u$"):
            connect([memoryless(lambda u: u, 1, 1, name="k")], {"k.u": "k.y"})

    def test_loop_through_feedthrough_lti(self):
        a = linear_system([[-1.0]], [[1.0]], [[1.0]], [[1.0]], name="a")
        b = memoryless(lambda u: u, 1, 1, name="b")
        with pytest.raises(AlgebraicLoopError, match=r"a\.y -> b\.u -> b\.y -> a\.u|b\.y -> a\.u -> a\.y -> b\.u"):
            connect([a, b], {"b.u": "a.y", "a.u": "b.y"})

    def test_state_breaks_the_loop(self):
        a = linear_system([[-1.0]], [[1.0]], [[1.0]], name="a")       # y = x: no feedthrough
        b = memoryless(lambda u: u, 1, 1, name="b")
        connect([a, b], {"b.u": "a.y", "a.u": "b.y"})

    def test_long_chain_in_reverse_order(self):
        """Outputs follow the topological order, whatever order the blocks are given in; no recursion limit."""
        n = 1500
        blocks = [memoryless(lambda u: u + 1.0, 1, 1, name=f"m{k}") for k in range(n)]
        src = HybridSubsystem(None, None, everywhere, nowhere, None, state_dim=1, name="src")
        sink = HybridSubsystem(lambda x, u: u, None, state_dim=1, input_dim=1, name="sink")
        conns = {"m0.u": "src.y", "sink.u": f"m{n - 1}.y"}
        conns.update({f"m{k}.u": f"m{k - 1}.y" for k in range(1, n)})
        loop = connect([sink] + blocks[::-1] + [src], conns)
        x = loop.initial_state(src=[2.0], sink=[0.0])
        assert loop.flow(x)[loop.slice("sink")][0] == 2.0 + n
        assert loop.dimension == 2 + n + 2


class TestLayout:
    def test_state_names_slices_counters(self):
        loop = sampled_loop(np.zeros((2, 2)), np.ones((2, 1)), np.eye(2), [[1.0, 1.0]], 0.1)
        assert loop.state_names == ("plant.x0", "plant.x1", "zoh.z0", "zoh.z1", "zoh.tau",
                                    "plant.j", "zoh.j", "gain.j")
        assert loop.slice("plant") == slice(0, 2) and loop.slice("zoh") == slice(2, 5)
        assert loop.slice("gain") == slice(5, 5)
        assert [loop.counter_index(n) for n in ("plant", "zoh", "gain")] == [5, 6, 7]
        x0 = loop.initial_state(plant=[1, 2], zoh=[0, 0, 0.1])
        np.testing.assert_array_equal(x0, [1, 2, 0, 0, 0.1, 0, 0, 0])
        assert loop.split(x0)["zoh"].tolist() == [0, 0, 0.1]
        assert isinstance(loop, hybrid.HybridSystem) and isinstance(loop, CompositeSystem)

    def test_unknown_name(self):
        loop = sampled_loop(np.zeros((1, 1)), np.ones((1, 1)), np.eye(1), [[1.0]], 0.1)
        with pytest.raises(WiringError, match="no subsystem named 'ctrl'"):
            loop.slice("ctrl")
        with pytest.raises(WiringError, match=r"zoh has 2 states \(z, tau\), got 1"):
            loop.initial_state(plant=[0.0], zoh=[0.0])
        with pytest.raises(WiringError, match="no state given for zoh"):
            loop.initial_state(plant=[0.0])

    def test_everywhere_flow_sets_are_skipped(self):
        loop = sampled_loop(np.zeros((1, 1)), np.ones((1, 1)), np.eye(1), [[1.0]], 0.1)
        assert "_guard_c" in loop.source and "x0 = " not in loop.source.split("def _guard_c")[1].split("def")[0]
        lone = connect([clock()], {})
        assert lone.flow_set is everywhere and lone.jump_set is nowhere


class TestSampledData:
    A = np.array([[0.0, 1.0], [-2.0, -0.3]])
    B = np.array([[0.0], [1.0]])
    K = np.array([[1.5, 0.8]])
    T = 0.1

    def solve(self, t_end=2.0, **kw):
        loop = sampled_loop(self.A, self.B, np.eye(2), self.K, self.T)
        x0 = loop.initial_state(plant=[1.0, -0.5], zoh=[0.0, 0.0, self.T])    # tau = T: sample at t = 0
        return loop, hybrid.solve(loop, x0, (0.0, t_end), **{**TIGHT, **kw})

    def test_matches_exact_discretisation(self):
        loop, sol = self.solve()
        Ad, Bd = discretised(self.A, self.B, self.T)
        Phi = Ad - Bd @ self.K
        pre = sol.pre_jump_states[:, loop.slice("plant")]
        xk = np.array([1.0, -0.5])
        for k in range(len(pre)):
            np.testing.assert_allclose(pre[k], xk, rtol=0, atol=1e-9, err_msg=f"sample {k}")
            xk = Phi @ xk
        assert len(pre) == 20

    def test_jumps_at_exact_multiples_of_the_period(self):
        _, sol = self.solve(t_end=10.05, rtol=1e-6, atol=1e-9)
        k = np.arange(sol.jump_count)
        assert sol.jump_count == 101
        np.testing.assert_allclose(sol.jump_times, k * self.T, rtol=0, atol=1e-12)

    def test_held_value_is_the_sample(self):
        loop, sol = self.solve()
        post = sol.post_jump_states
        np.testing.assert_array_equal(post[:, 2:4], sol.pre_jump_states[:, 0:2])

    def test_terminations(self):
        _, sol = self.solve(t_end=0.55)
        assert sol.termination is TerminationCause.T_END and sol.t_final == 0.55
        _, sol = self.solve(t_end=5.0, j_max=7)
        assert sol.termination is TerminationCause.J_END and sol.jump_count == 7
        assert math.isclose(sol.t_final, 0.6, abs_tol=1e-12)

    def test_counters(self):
        loop, sol = self.solve()
        counts = loop.jump_counts(sol.x_final)
        assert counts == {"plant": 0, "zoh": 20, "gain": 0}


class TestIndependentJumps:
    def two_samplers(self, T1, T2):
        c = clock()
        z1 = zero_order_hold(T1, 1, name="fast")
        z2 = zero_order_hold(T2, 1, name="slow")
        loop = connect([c, z1, z2], {"fast.u": "clock.y", "slow.u": "clock.y"})
        return loop, loop.initial_state(clock=[0.0], fast=[-1.0, T1], slow=[-1.0, T2])

    def test_common_multiples_jump_together(self):
        loop, x0 = self.two_samplers(0.2, 0.3)
        sol = hybrid.solve(loop, x0, (0.0, 1.25), **TIGHT)
        fast = [round(0.2 * k, 9) for k in range(7)]
        slow = [round(0.3 * k, 9) for k in range(5)]
        union = sorted(set(fast) | set(slow))
        np.testing.assert_allclose(sol.jump_times, union, atol=1e-12)     # one composite jump per instant
        cf, cs = loop.counter_index("fast"), loop.counter_index("slow")
        for i in sol.jump_indices:
            t = round(float(sol.t[i]), 9)
            d_fast = sol.x[i, cf] - sol.x[i - 1, cf]
            d_slow = sol.x[i, cs] - sol.x[i - 1, cs]
            assert (d_fast, d_slow) == (float(t in fast), float(t in slow)), t
            if t in (0.0, 0.6, 1.2):
                assert d_fast == d_slow == 1.0
        assert loop.jump_counts(sol.x_final) == {"clock": 0, "fast": 7, "slow": 5}
        # each hold has its own samples of the clock
        z_fast = sol.x_final[loop.slice("fast")][0]
        z_slow = sol.x_final[loop.slice("slow")][0]
        assert math.isclose(z_fast, 1.2, abs_tol=1e-9) and math.isclose(z_slow, 1.2, abs_tol=1e-9)

    @settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(n1=st.integers(1, 6), n2=st.integers(1, 6), base=st.sampled_from([0.05, 0.1, 0.25]))
    def test_counts_match_floor(self, n1, n2, base):
        T1, T2 = n1 * base, n2 * base
        t_end = 12.5 * base            # never on a sample instant
        loop, x0 = self.two_samplers(T1, T2)
        sol = hybrid.solve(loop, x0, (0.0, t_end), rtol=1e-8, atol=1e-10)
        counts = loop.jump_counts(sol.x_final)
        assert counts["fast"] == math.floor(t_end / T1) + 1
        assert counts["slow"] == math.floor(t_end / T2) + 1
        n_common = math.floor(t_end / (math.lcm(n1, n2) * base)) + 1
        assert sol.jump_count == counts["fast"] + counts["slow"] - n_common


    def test_the_label_of_a_jump_reuses_its_inputs_and_guard_values_at_any_tol(self):
        # slow's D guard is 1e-7: outside jump_tol (1e-9), inside a label's tol of 1e-6
        calls = []
        c = counting_clock(calls)
        loop = connect([c, zero_order_hold(0.2, 1, name="fast"), zero_order_hold(0.3, 1, name="slow")],
                       {"fast.u": "clock.y", "slow.u": "clock.y"})
        x = loop.initial_state(clock=[0.5], fast=[0.0, 0.2], slow=[0.0, 0.3 - 1e-7])
        xp = loop.jump(x)
        assert loop.jump_counts(xp) == {"clock": 0, "fast": 1, "slow": 0}
        n = len(calls)
        assert loop.jump_label(x, tol=1e-6) == "fast & slow" and len(calls) == n    # the jump's values
        assert loop.jump_label(x, tol=1e-6) == "fast & slow" and len(calls) > n     # taken once
        assert loop.jump_label(x) == "fast"


class TestInputDependentSets:
    """Thermostat: the heater's C and D depend on its input (the room temperature)."""

    lo, hi = 1.0, 1.5

    def build(self):
        room = HybridSubsystem(lambda x, u: -x + 2.0 * u, None, state_dim=1, input_dim=1, name="room")
        lo, hi = self.lo, self.hi
        on, off = Sublevel(lambda x: 0.5 - x[0]), Sublevel(lambda x: x[0] - 0.5)
        C = (off & Sublevel(lambda x, u: lo - u[0])) | (on & Sublevel(lambda x, u: u[0] - hi))
        D = (off & Sublevel(lambda x, u: u[0] - lo)) | (on & Sublevel(lambda x, u: hi - u[0]))
        heater = HybridSubsystem(None, lambda x, u: 1.0 - x, C, D, None, state_dim=1, input_dim=1,
                                 name="heater")
        return connect([room, heater], {"heater.u": "room.y", "room.u": "heater.y"})

    def test_switching_times(self):
        loop = self.build()
        x0 = loop.initial_state(room=[1.2], heater=[1.0])
        sol = hybrid.solve(loop, x0, (0.0, 5.0), **TIGHT)
        # heating: x = 2 - 0.8 e^{-t} reaches 1.5; cooling: 1.5 e^{-s} reaches 1; then heating from 1
        t1 = math.log(0.8 / 0.5)
        t2 = t1 + math.log(1.5)
        t3 = t2 + math.log(2.0)
        np.testing.assert_allclose(sol.jump_times[:3], [t1, t2, t3], rtol=0, atol=1e-9)
        assert sol.termination is TerminationCause.T_END
        assert loop.jump_counts(sol.x_final)["heater"] == sol.jump_count
        assert loop.jump_counts(sol.x_final)["room"] == 0

    def test_lifted_atoms_compute_the_inputs_only_for_functions_of_u(self):
        # the atoms of the composite D (the solver's half-open rule evaluates them after a jump)
        calls = []
        c = counting_clock(calls)
        D = Sublevel(lambda x: x[0] - 1.0) & Sublevel(lambda x, u: u[0] - 2.0)
        b = HybridSubsystem(None, lambda x, u: x, everywhere, D, None, state_dim=1, input_dim=1, name="b")
        loop = connect([c, b], {"b.u": "clock.y"})
        of_x, of_u = loop.jump_set.atoms()
        x = loop.initial_state(clock=[3.0], b=[0.5])
        assert of_x.guard()(x, 0.0, 0) == -0.5 and calls == []
        assert of_u.guard()(x, 0.0, 0) == 1.0 and calls == [1]

    def test_leaving_the_intersection_of_flow_sets(self):
        """C is the intersection: one subsystem that cannot flow stops the whole."""
        stopper = HybridSubsystem(lambda x, u: np.ones(1), None, Sublevel(lambda x: x[0] - 1.0), nowhere,
                                  None, state_dim=1, name="stopper")
        loop = connect([clock(), stopper], {})
        sol = hybrid.solve(loop, loop.initial_state(clock=[0.0], stopper=[0.0]), (0.0, 5.0))
        assert sol.termination is TerminationCause.NOT_IN_C_OR_D
        assert math.isclose(sol.t_final, 1.0, abs_tol=1e-9)


class TestTimeAndOwnCounter:
    def test_jump_map_sees_own_counter_and_t(self):
        seen = []

        def g(x, u, t, j):
            seen.append((round(t, 9), j))
            return np.array([x[0] - 1.0])

        ticker = HybridSubsystem(lambda x, u, t, j: np.ones(1), g, Sublevel(lambda x: x[0] - 1.0),
                                 Sublevel(lambda x: 1.0 - x[0]), None, state_dim=1, name="ticker")
        z = zero_order_hold(0.5, 1, name="zoh")
        loop = connect([z, ticker], {"zoh.u": "ticker.y"})
        sol = hybrid.solve(loop, loop.initial_state(ticker=[0.0], zoh=[0.0, 0.5]), (0.0, 3.2), **TIGHT)
        assert seen == [(1.0, 0), (2.0, 1), (3.0, 2)]     # own counter, not the composite j (2, 5, 8)
        assert sol.jump_count == 7 + 3 - 3


class TestFlatEquivalence:
    @settings(max_examples=50, deadline=None)
    @given(st.lists(st.floats(-10, 10), min_size=5, max_size=5),
           st.lists(st.floats(-3, 3), min_size=6, max_size=6))
    def test_flow_map_equals_hand_written(self, x, ab):
        A = np.array(ab[:4]).reshape(2, 2)
        B = np.array(ab[4:6]).reshape(2, 1)
        K = np.array([[0.7, -0.2]])
        loop = sampled_loop(A, B, np.eye(2), K, 0.1)
        x = np.array(x + [0.0, 0.0, 0.0])

        def flat(x):
            return np.concatenate([A @ x[:2] + B @ (-K @ x[2:4]), [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])

        np.testing.assert_allclose(loop.flow(x), flat(x), rtol=1e-14, atol=1e-14)


class TestDocs:
    def test_user_guide_example_runs(self):
        text = DOCS.read_text()
        blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
        assert blocks, "docs/composite.md has no python example"
        for code in blocks:
            exec(compile(code, str(DOCS), "exec"), {})


class TestListSignals:
    """signals='list': the same solution as arrays, blocks written on lists of floats."""

    @staticmethod
    def blocks(as_list):
        def seq(v):
            return v if type(v) is list else v.tolist()

        def plant_f(x, u):
            x, u = seq(x), seq(u)
            return [x[1], -2.0 * x[0] - 0.3 * x[1] + u[0]]

        def ctrl_out(x, u):
            u = seq(u)
            y = [-1.5 * u[0] - 0.8 * u[1]]
            return y if as_list else np.array(y)

        def plant_out(x):
            y = seq(x)
            return y if as_list else np.array(y)

        plant = HybridSubsystem(plant_f, None, output=plant_out, state_dim=2, input_dim=1, output_dim=2,
                                name="plant", lists=True)
        ctrl = HybridSubsystem(None, None, output=ctrl_out, state_dim=0, input_dim=2, output_dim=1,
                               name="ctrl", feedthrough=True, lists=True)
        hold = zero_order_hold(0.1, 1, name="zoh")
        return [plant, ctrl, hold]

    def test_same_solution_as_arrays(self):
        conn = {"ctrl.u": "plant.y", "zoh.u": "ctrl.y", "plant.u": "zoh.y[0:1]"}
        a = connect(self.blocks(False), conn)
        b = connect(self.blocks(True), conn, signals="list")
        assert "xl = x.tolist()" in b.source and "xl = x.tolist()" not in a.source
        assert "_L(_h2(" in b.source          # the ready-made hold keeps arrays, converted for it
        x0 = a.initial_state(plant=[1.0, 0.0], zoh=[0.0, 0.1])
        sa = hybrid.solve(a, x0, (0.0, 3.0), rtol=1e-10, atol=1e-12)
        sb = hybrid.solve(b, x0, (0.0, 3.0), rtol=1e-10, atol=1e-12)
        assert sa.jump_count == sb.jump_count == 30
        assert np.array_equal(sa.jump_times, sb.jump_times)
        assert np.allclose(sa.x_final, sb.x_final, rtol=0, atol=1e-14)

    def test_list_mode_wants_list_outputs(self):
        conn = {"ctrl.u": "plant.y", "zoh.u": "ctrl.y", "plant.u": "zoh.y[0:1]"}
        loop = connect(self.blocks(False), conn, signals="list")
        with pytest.raises(ValueError, match="signals='list' the output must return a list"):
            hybrid.solve(loop, loop.initial_state(plant=[1.0, 0.0], zoh=[0.0, 0.1]), (0.0, 1.0))
        with pytest.raises(ValueError, match="signals must be 'array' or 'list'"):
            connect(self.blocks(True), conn, signals="tuple")


def test_a_block_exception_is_the_users_own_with_a_note_naming_the_block():
    class TwoArgError(Exception):
        def __init__(self, code, detail):
            super().__init__(code, detail)
            self.code = code

    def bad_flow(x, u):
        raise TwoArgError(7, "sensor offline")

    from hybrid.composite import HybridSubsystem, connect
    blk = HybridSubsystem(bad_flow, None, state_dim=1, input_dim=0, output_dim=1, name="tank")
    import hybrid
    sys_ = connect([blk], {})
    with pytest.raises(TwoArgError) as info:
        hybrid.solve(sys_, sys_.initial_state(tank=[0.0]), (0.0, 1.0))
    assert info.value.code == 7
    assert any("tank" in n for n in getattr(info.value, "__notes__", []))
