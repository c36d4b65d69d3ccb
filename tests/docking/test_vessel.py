"""Tests of docking.vessel: presets, closed-form responses, Froude scaling, validation."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad, solve_ivp
from scipy.linalg import expm

from docking import vessel as V
from docking.errors import ConfigError

finite = st.floats(-2.0, 2.0, allow_nan=False)


def _digits_close(actual, printed):
    """True if ``actual`` rounds to ``printed`` at the printed number of decimals."""
    s = repr(float(printed))
    dec = len(s.split(".")[1]) if "." in s else 0
    return abs(actual - printed) <= 0.5 * 10 ** (-dec) + 1e-12


class TestPresets:
    def test_cs3_bis_scaling_matches_printed_digits(self):
        p = V.preset("cs3")
        M_print = [[97.52, 0, 0], [0, 163.50, -12.68], [0, -12.68, 42.95]]
        D_print = [[6.909, 0, 0], [0, 22.83, -4.717], [0, -1.560, 23.09]]
        for i in range(3):
            for j in range(3):
                assert _digits_close(p.M[i, j], M_print[i][j]), (i, j, p.M[i, j])
                if (i, j) != (1, 2):
                    assert _digits_close(p.D[i, j], D_print[i][j]), (i, j, p.D[i, j])
        # D23 = 86.5 sqrt(9.81/1.971) (-0.0124) 1.971 = -4.71645, which rounds to -4.716; the printed
        # -4.717 follows from rounding m sqrt(g/L) = 192.98 to 193.0 first. Hold it to the exact product.
        assert p.D[1, 2] == pytest.approx(-4.71645, abs=5e-6)
        assert abs(p.D[1, 2] - D_print[1][2]) < 1e-3

    def test_cs3_time_constants(self):
        p = V.preset("cs3")
        tc = np.diag(p.M) / np.diag(p.D)
        np.testing.assert_allclose(tc, [14.1, 7.2, 1.9], atol=0.06)

    def test_cs3_hull_data_from_appendix_b(self):
        p = V.preset("cs3")
        assert (p.mass, p.L_pp, p.L_oa, p.beam, p.draught, p.I_z) == (86.5, 1.971, 2.275, 0.437, 0.153, 18.939)
        assert not p.coriolis and p.damping_nl is None
        assert p.sources  # every preset says where its numbers come from

    def test_cybership2_matrices(self):
        p = V.preset("cybership2")
        np.testing.assert_allclose(p.M, [[25.8, 0, 0], [0, 33.8, 23.8 * 0.046], [0, 23.8 * 0.046, 2.76]])
        np.testing.assert_allclose(p.D, [[0.72253, 0, 0], [0, 0.88965, 7.25], [0, -0.0313, 1.9]])
        assert p.coriolis and p.damping_nl.Y_vv == -36.47287

    def test_cybership2_nonlinear_damping_matrix(self):
        p = V.preset("cybership2")
        u, v, r = 0.3, -0.2, 0.1
        D = V.damping_matrix(p, (u, v, r))
        assert D[0, 0] == pytest.approx(0.72253 + 1.32742 * 0.3 + 5.86643 * 0.09)
        assert D[1, 1] == pytest.approx(0.88965 + 36.47287 * 0.2 + 0.805 * 0.1)
        assert D[1, 2] == pytest.approx(7.25 + 0.845 * 0.2 + 3.45 * 0.1)
        assert D[2, 1] == pytest.approx(-0.0313 - 3.95645 * 0.2 - 0.13 * 0.1)
        assert D[2, 2] == pytest.approx(1.9 - 0.08 * 0.2 + 0.75 * 0.1)  # N_|v|r = +0.080

    def test_psv_is_cs3_times_30(self):
        p, q = V.preset("cs3"), V.preset("psv")
        assert q.mass == pytest.approx(86.5 * 27000)
        assert q.L_pp == pytest.approx(59.13)
        assert q.I_z == pytest.approx(18.939 * 30 ** 5)
        assert q.M[2, 2] == pytest.approx(p.M[2, 2] * 30 ** 5)
        assert q.D[1, 2] == pytest.approx(p.D[1, 2] * 30 ** 3.5)
        assert q.D[0, 0] == pytest.approx(p.D[0, 0] * 30 ** 2.5)

    def test_unknown_preset_names_field(self):
        with pytest.raises(ConfigError) as e:
            V.preset("titanic")
        assert e.value.field == "vessel.preset" and "cs3" in str(e.value)

    def test_outline_spans_loa_and_beam(self):
        p = V.preset("cs3")
        o = V.outline(p)
        assert np.array_equal(o[0], o[-1])
        assert o[:, 0].max() - o[:, 0].min() == pytest.approx(p.L_oa)
        assert o[:, 1].max() - o[:, 1].min() == pytest.approx(p.beam)


class TestValidation:
    @pytest.mark.parametrize("field,value", [("mass", -1.0), ("mass", float("nan")), ("L_pp", 0.0),
                                             ("beam", "wide"), ("I_z", -3.0), ("draught", True)])
    def test_bad_scalar_names_field(self, field, value):
        with pytest.raises(ConfigError) as e:
            V.preset("cs3").replace(**{field: value})
        assert e.value.field == f"vessel.{field}"

    def test_loa_shorter_than_lpp(self):
        with pytest.raises(ConfigError) as e:
            V.preset("cs3").replace(L_oa=1.0)
        assert e.value.field == "vessel.L_oa" and "1.971" in str(e.value)

    def test_mass_matrix_not_positive_definite(self):
        M = np.array(V.preset("cs3").M)
        M[2, 2] = -1.0
        with pytest.raises(ConfigError) as e:
            V.preset("cs3").replace(M=M)
        assert e.value.field == "vessel.M"

    def test_mass_matrix_wrong_shape_and_coupling(self):
        with pytest.raises(ConfigError, match="3x3"):
            V.preset("cs3").replace(M=np.eye(2))
        M = np.array(V.preset("cs3").M)
        M[0, 1] = 1.0
        with pytest.raises(ConfigError) as e:
            V.preset("cs3").replace(M=M)
        assert e.value.field == "vessel.M"

    def test_negative_damping(self):
        D = np.array(V.preset("cs3").D)
        D[1, 1] = -1.0
        with pytest.raises(ConfigError) as e:
            V.preset("cs3").replace(D=D)
        assert e.value.field == "vessel.D"

    def test_nonlinear_damping_sign(self):
        with pytest.raises(ConfigError) as e:
            V.NonlinearDamping(X_uu=1.0)
        assert e.value.field == "vessel.damping_nl.X_uu"

    def test_params_are_frozen_and_compare(self):
        p = V.preset("cs3")
        with pytest.raises(Exception):
            p.mass = 1.0
        with pytest.raises(ValueError):
            p.M[0, 0] = 1.0
        assert p == V.preset("cs3") and p != V.preset("psv")


class TestModel:
    def test_rotation(self):
        R = V.rotation(math.pi / 2)
        np.testing.assert_allclose(R @ [1.0, 0.0, 0.3], [0.0, 1.0, 0.3], atol=1e-15)
        R = V.rotation(0.7)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-15)

    @given(st.tuples(finite, finite, finite))
    def test_coriolis_does_no_work(self, nu):
        p = V.preset("cybership2")
        C = V.coriolis_matrix(p, nu)
        np.testing.assert_allclose(C + C.T, 0.0, atol=1e-14)
        assert abs(np.dot(nu, C @ np.array(nu))) < 1e-12

    @settings(max_examples=50)
    @given(st.sampled_from(["cs3", "cybership2", "psv"]), st.tuples(*[finite] * 9))
    def test_fast_equals_reference(self, name, z):
        p = V.preset(name)
        eta, nu, tau = np.array(z[:3]), np.array(z[3:6]), np.array(z[6:]) * p.mass
        ed, nd = V.vessel_derivative(p, eta, nu, tau)
        fast = V.VesselDynamics(p).derivative(eta[2], *nu, *tau)
        np.testing.assert_allclose(fast, np.r_[ed, nd], rtol=1e-12, atol=1e-12 * (1 + np.abs(nd).max()))

    def test_open_water_matches_expm(self):
        """Linear cs3 with constant body-frame load: nu and psi from expm, N and E by quadrature."""
        p = V.preset("cs3")
        vd = V.VesselDynamics(p)
        Mi = np.linalg.inv(p.M)
        tau = np.array([3.0, -2.0, 1.5])
        nu0 = np.array([0.1, 0.05, -0.02])
        eta0 = np.array([1.0, -2.0, 0.4])
        # augmented linear system z = (nu, psi, 1): nu' = -Mi D nu + Mi tau, psi' = r
        A = np.zeros((5, 5))
        A[:3, :3] = -Mi @ p.D
        A[:3, 4] = Mi @ tau
        A[3, 2] = 1.0
        z0 = np.r_[nu0, eta0[2], 1.0]

        def exact(t):
            return expm(A * t) @ z0

        def ned_rate(t, k):
            u, v, r, psi, _ = exact(t)
            return (math.cos(psi) * u - math.sin(psi) * v) if k == 0 else (math.sin(psi) * u + math.cos(psi) * v)

        sol = solve_ivp(lambda t, x: vd.derivative(x[2], x[3], x[4], x[5], *tau), (0, 20.0),
                        np.r_[eta0, nu0], method="DOP853", rtol=1e-12, atol=1e-13, dense_output=True)
        for t in (0.5, 3.0, 11.0, 20.0):
            z = exact(t)
            x = sol.sol(t)
            np.testing.assert_allclose(x[3:], z[:3], rtol=1e-9, atol=1e-12)
            assert x[2] == pytest.approx(z[3], abs=1e-10)
            for k in (0, 1):
                ref = eta0[k] + quad(ned_rate, 0.0, t, args=(k,), epsabs=1e-13, epsrel=1e-13, limit=200)[0]
                assert x[k] == pytest.approx(ref, abs=1e-9)
        # and steady state is D^-1 tau
        np.testing.assert_allclose(exact(400.0)[:3], np.linalg.solve(p.D, tau), rtol=1e-8)

    def test_surge_step_closed_form(self):
        """Pure surge at fixed heading: u = (X/d)(1 - exp(-t d/m)), N = (X/d)(t - m/d (1 - exp(-t d/m)))."""
        p = V.preset("cs3")
        vd = V.VesselDynamics(p)
        m, d, X = p.M[0, 0], p.D[0, 0], 5.0
        sol = solve_ivp(lambda t, x: vd.derivative(x[2], x[3], x[4], x[5], X, 0.0, 0.0), (0, 30.0),
                        np.zeros(6), method="DOP853", rtol=1e-12, atol=1e-14)
        t = 30.0
        a = d / m
        assert sol.y[3, -1] == pytest.approx(X / d * (1 - math.exp(-a * t)), rel=1e-10)
        assert sol.y[0, -1] == pytest.approx(X / d * (t - (1 - math.exp(-a * t)) / a), rel=1e-10)
        assert abs(sol.y[1, -1]) < 1e-14 and abs(sol.y[2, -1]) < 1e-14


class TestFroude:
    @pytest.mark.parametrize("name,lam", [("cs3", 30.0), ("cybership2", 70.0), ("cs3", 0.25)])
    def test_time_response_maps_by_froude_laws(self, name, lam):
        small = V.preset(name)
        big = V.froude_scale(small, lam)
        s = math.sqrt(lam)
        load = np.array([lam ** 3, lam ** 3, lam ** 4])
        state = np.array([lam, lam, 1.0, s, s, 1 / s])

        def tau_small(t):
            return np.array([2.0 * math.sin(0.3 * t), 1.0 + math.cos(0.5 * t), 0.5 * math.sin(0.2 * t + 1)])

        def rhs(vd, tau):
            return lambda t, x: vd.derivative(x[2], x[3], x[4], x[5], *tau(t))

        x0 = np.array([0.5, -0.3, 0.2, 0.1, 0.02, 0.01])
        T = 40.0
        a = solve_ivp(rhs(V.VesselDynamics(small), tau_small), (0, T), x0, method="DOP853",
                      rtol=1e-13, atol=1e-15, dense_output=True)
        b = solve_ivp(rhs(V.VesselDynamics(big), lambda t: load * tau_small(t / s)), (0, T * s), x0 * state,
                      method="DOP853", rtol=1e-13, atol=1e-15 * lam, dense_output=True)
        for t in (1.0, 10.0, 25.0, T):
            xa, xb = a.sol(t) * state, b.sol(t * s)
            np.testing.assert_allclose(xb, xa, rtol=1e-9, atol=1e-9 * np.abs(xa).max())

    def test_scale_round_trip(self):
        p = V.preset("cybership2")
        q = V.froude_scale(V.froude_scale(p, 7.0), 1 / 7.0)
        np.testing.assert_allclose(q.M, p.M, rtol=1e-12)
        np.testing.assert_allclose(q.D, p.D, rtol=1e-12)
        assert q.damping_nl.N_rr == pytest.approx(p.damping_nl.N_rr, rel=1e-12)

    def test_density_ratio(self):
        q = V.froude_scale(V.preset("cs3"), 30.0, rho_ratio=1.025)
        assert q.mass == pytest.approx(86.5 * 27000 * 1.025)

    def test_bad_scale_names_field(self):
        with pytest.raises(ConfigError) as e:
            V.froude_scale(V.preset("cs3"), -2)
        assert e.value.field == "scale"
