"""Tests of docking.thrusters: saturation, lag (5.1), Froude scaling, validation."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from docking import thrusters as T
from docking.errors import ConfigError

forces = st.floats(-100.0, 100.0, allow_nan=False)


def test_cs3_preset_from_thesis():
    p = T.preset("cs3")
    assert p.tau_max == (10.0, 10.0, 12.0)
    assert p.time_constant == (0.5, 0.5, 0.5)
    assert "5.1" in p.sources["time_constant"]


@given(st.tuples(forces, forces, forces))
def test_saturation_is_clip(cmd):
    lim = (10.0, 10.0, 12.0)
    out = T.saturate(cmd, lim)
    np.testing.assert_array_equal(out, np.clip(cmd, -np.array(lim), lim))


@given(st.tuples(forces, forces, forces), st.tuples(forces, forces, forces))
def test_actuator_equals_lag_rate(tau, cmd):
    p = T.preset("cs3")
    a = T.GeneralisedThrust(p).produced_rate(tau, cmd)
    b = T.lag_rate(tau, cmd, p)
    np.testing.assert_allclose(a, b, rtol=1e-15, atol=1e-13)


def test_step_response_closed_form():
    """T tau' + tau = sat(u): tau(t) = sat(u) (1 - exp(-t/T)); a 30 N surge command saturates at 10 N."""
    p = T.ThrusterParams(tau_max=(10.0, 10.0, 12.0), time_constant=(0.5, 0.8, 1.3))
    act = T.GeneralisedThrust(p)
    cmd = (30.0, -4.0, -50.0)
    sol = solve_ivp(lambda t, x: act.produced_rate(x, cmd), (0, 3.0), np.zeros(3), rtol=1e-11, atol=1e-13,
                    dense_output=True)
    for t in (0.1, 0.5, 2.0):
        exact = np.array([10.0, -4.0, -12.0]) * (1 - np.exp(-t / np.array([0.5, 0.8, 1.3])))
        np.testing.assert_allclose(sol.sol(t), exact, rtol=1e-8)


def test_froude_scaling():
    q = T.preset("psv")
    assert q.tau_max == pytest.approx((10 * 27000, 10 * 27000, 12 * 30 ** 4))
    assert q.time_constant == pytest.approx((0.5 * math.sqrt(30),) * 3)
    # the scaled lag maps exactly: tau_psv(t sqrt(lam)) = lam^3 tau_cs3(t)
    p = T.preset("cs3")
    a, b = T.GeneralisedThrust(p), T.GeneralisedThrust(q)
    lam, s = 30.0, math.sqrt(30.0)
    ra = solve_ivp(lambda t, x: a.produced_rate(x, (20 * math.sin(t), 3.0, 1.0)), (0, 4), np.zeros(3),
                   rtol=1e-12, atol=1e-14)
    rb = solve_ivp(lambda t, x: b.produced_rate(x, (20 * lam ** 3 * math.sin(t / s), 3 * lam ** 3, lam ** 4)),
                   (0, 4 * s), np.zeros(3), rtol=1e-12, atol=1e-14 * lam ** 4)
    np.testing.assert_allclose(rb.y[:, -1], ra.y[:, -1] * [lam ** 3, lam ** 3, lam ** 4], rtol=1e-9)


@pytest.mark.parametrize("kwargs,field", [
    (dict(tau_max=(10, -1, 12)), "thrusters.tau_max[1]"),
    (dict(tau_max=(10, 10)), "thrusters.tau_max"),
    (dict(tau_max=5), "thrusters.tau_max"),
    (dict(time_constant=0.0), "thrusters.time_constant[0]"),
    (dict(time_constant=(0.5, 0.5, float("inf"))), "thrusters.time_constant[2]"),
    (dict(time_constant="slow"), "thrusters.time_constant"),
])
def test_validation_names_field(kwargs, field):
    with pytest.raises(ConfigError) as e:
        T.ThrusterParams(**kwargs)
    assert e.value.field == field


def test_unknown_preset():
    with pytest.raises(ConfigError) as e:
        T.preset("tug")
    assert e.value.field == "thrusters.preset"
