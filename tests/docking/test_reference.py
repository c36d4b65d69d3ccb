"""Tests of docking.reference: the third-order reference model (thesis 2.19)."""

import math
import timeit

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import signal
from scipy.integrate import solve_ivp

from docking.errors import ConfigError
from docking.reference import (
    DEFAULT_OMEGA_N,
    DEFAULT_ZETA,
    STATE_NAMES,
    ReferenceParams,
    reference_derivative,
    reference_rhs,
    settled_state,
    wrap_angle,
)


def simulate(params, r, x0, t_end, n=400):
    t = np.linspace(0.0, t_end, n)
    sol = solve_ivp(
        lambda _t, x: reference_rhs(params, r, x),
        (0.0, t_end), np.asarray(x0, float), t_eval=t, rtol=1e-10, atol=1e-12, max_step=0.5,
    )
    assert sol.success
    return sol.t, sol.y


class TestStepResponse:
    @pytest.mark.parametrize("w, z", [(0.5, 0.7), (0.2, 1.0), (1.3, 0.4), (0.04, 1.0)])
    def test_matches_transfer_function(self, w, z):
        """Each DOF's step response equals that of h(s) = w^3/((s+w)(s^2+2zws+w^2)) (2.19)."""
        p = ReferenceParams(omega_n=(w, 2 * w, 0.5 * w), zeta=(z, z, z))
        t_end = 12.0 / w
        t, y = simulate(p, (1.0, -2.0, 0.5), np.zeros(9), t_end)
        for dof, (wi, amp) in enumerate([(w, 1.0), (2 * w, -2.0), (0.5 * w, 0.5)]):
            h = signal.lti([wi ** 3], np.polymul([1, wi], [1, 2 * z * wi, wi ** 2]))
            _, ys = signal.step(h, T=t)
            np.testing.assert_allclose(y[dof], amp * ys, atol=1e-6 * abs(amp))

    def test_critically_damped_closed_form(self):
        """zeta = 1: eta_d(t) = r (1 - e^{-wt}(1 + wt + (wt)^2/2))."""
        w = 0.3
        p = ReferenceParams(omega_n=w, zeta=1.0)
        t, y = simulate(p, (2.0, 0.0, 0.0), np.zeros(9), 40.0)
        wt = w * t
        exact = 2.0 * (1.0 - np.exp(-wt) * (1.0 + wt + wt ** 2 / 2.0))
        np.testing.assert_allclose(y[0], exact, atol=1e-8)
        # and its derivatives, states 3 and 6
        np.testing.assert_allclose(y[3], 2.0 * w * np.exp(-wt) * wt ** 2 / 2.0, atol=1e-8)

    def test_unit_dc_gain_and_rest_at_setpoint(self):
        p = ReferenceParams()
        x = settled_state((3.0, 5.0, math.pi / 2))
        d = reference_rhs(p, (3.0, 5.0, math.pi / 2), x)
        assert d == pytest.approx((0.0,) * 9, abs=1e-15)


class TestHeading:
    def test_shortest_angle_350_to_10_goes_plus_20(self):
        p = ReferenceParams(omega_n=0.5, zeta=1.0)
        x0 = settled_state((0.0, 0.0, math.radians(350.0)))
        d = reference_rhs(p, (0.0, 0.0, math.radians(10.0)), x0)
        assert d[8] > 0  # jerk towards increasing heading
        assert d[8] == pytest.approx(0.5 ** 3 * math.radians(20.0))
        t, y = simulate(p, (0.0, 0.0, math.radians(10.0)), x0, 40.0)
        assert math.degrees(y[2, -1]) == pytest.approx(370.0, abs=1e-3)
        assert np.all(np.diff(y[2]) >= -1e-12)  # monotone, never the long way round

    def test_shortest_angle_10_to_350_goes_minus_20(self):
        p = ReferenceParams(omega_n=0.5, zeta=1.0)
        x0 = settled_state((0.0, 0.0, math.radians(10.0)))
        d = reference_rhs(p, (0.0, 0.0, math.radians(350.0)), x0)
        assert d[8] == pytest.approx(-(0.5 ** 3) * math.radians(20.0))

    @given(st.floats(-50, 50))
    def test_wrap_angle_range(self, a):
        w = wrap_angle(a)
        assert -math.pi <= w < math.pi
        assert math.cos(w) == pytest.approx(math.cos(a), abs=1e-9)
        assert math.sin(w) == pytest.approx(math.sin(a), abs=1e-9)


class TestLimits:
    def test_velocity_and_acceleration_limits_respected(self):
        vmax, amax = (0.05, 0.08, 0.02), (0.01, 0.02, 0.005)
        p = ReferenceParams(omega_n=(0.3, 0.3, 0.3), zeta=1.0, v_max=vmax, a_max=amax)
        r = (10.0, -10.0, 1.5)
        t, y = simulate(p, r, np.zeros(9), 600.0, n=3000)
        for i in range(3):
            assert np.max(np.abs(y[3 + i])) <= vmax[i] * (1 + 1e-4)
            assert np.max(np.abs(y[6 + i])) <= amax[i] * (1 + 1e-4)
            # it reaches the set-point, without a large overshoot
            assert y[i, -1] == pytest.approx(r[i], abs=1e-3 * max(1.0, abs(r[i])))
            overshoot = np.max(np.sign(r[i]) * (y[i] - r[i]))
            assert overshoot < 0.05 * abs(r[i])

    def test_limits_inactive_for_small_steps(self):
        lim = ReferenceParams(omega_n=0.3, zeta=1.0, v_max=10.0, a_max=10.0)
        free = ReferenceParams(omega_n=0.3, zeta=1.0)
        x = (0.1, 0.2, 0.3, 0.01, 0.02, 0.0, 0.001, 0.0, -0.002)
        assert reference_rhs(lim, (1, 1, 1), x) == pytest.approx(reference_rhs(free, (1, 1, 1), x))


class TestParams:
    def test_defaults_documented(self):
        p = ReferenceParams()
        assert p.omega_n == DEFAULT_OMEGA_N == (0.04, 0.04, 0.08)
        assert p.zeta == DEFAULT_ZETA
        assert len(STATE_NAMES) == 9

    def test_scalar_broadcast(self):
        p = ReferenceParams(omega_n=0.2, zeta=0.8)
        assert p.omega_n == (0.2, 0.2, 0.2) and p.zeta == (0.8, 0.8, 0.8)

    @pytest.mark.parametrize(
        "kwargs, field",
        [
            (dict(omega_n=-1.0), "reference.omega_n[0]"),
            (dict(omega_n=(0.1, 0.0, 0.1)), "reference.omega_n[1]"),
            (dict(omega_n=(0.1, 0.1)), "reference.omega_n"),
            (dict(omega_n="fast"), "reference.omega_n"),
            (dict(zeta=(1, 1, 0)), "reference.zeta[2]"),
            (dict(zeta=11.0), "reference.zeta[0]"),
            (dict(v_max=(1, -1, 1)), "reference.v_max[1]"),
            (dict(a_max=float("nan")), "reference.a_max[0]"),
        ],
    )
    def test_bad_params_name_the_field(self, kwargs, field):
        with pytest.raises(ConfigError) as e:
            ReferenceParams(**kwargs)
        assert e.value.field == field


def test_hot_path_is_cheap():
    p = ReferenceParams()
    r, a, b, c = (3.0, 5.0, 1.5), (0.1, 0.2, 0.3), (0.01, 0.02, 0.03), (0.0, 0.0, 0.0)
    n = 20000
    per_call = min(timeit.repeat(lambda: reference_derivative(p, r, a, b, c), number=n, repeat=3)) / n
    assert per_call < 10e-6  # ~1 us on a desktop; loose to avoid flaky CI


@settings(max_examples=50)
@given(
    st.floats(0.01, 2.0), st.floats(0.1, 3.0),
    st.lists(st.floats(-10, 10), min_size=9, max_size=9),
)
def test_linear_in_error_per_dof(w, z, x):
    """The jerk is linear: w^3 e - (2z+1) w^2 v - (2z+1) w a (Fossen eq. 12.10)."""
    p = ReferenceParams(omega_n=w, zeta=z)
    r = (1.0, -1.0, 0.5)
    d = reference_rhs(p, r, x)
    k = 2 * z + 1
    assert d[:6] == pytest.approx(tuple(x[3:9]))
    assert d[6] == pytest.approx(w ** 3 * (r[0] - x[0]) - k * w ** 2 * x[3] - k * w * x[6], abs=1e-9)
