"""Tests of docking.wind: wind in time, NORSOK gusts, Froude mapping, loads, current."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import integrate, signal

from docking.errors import ConfigError
from docking.wind import (
    CS3_WINDAGE,
    RHO_AIR,
    CurrentParams,
    Wind,
    WindParams,
    calibrate_windage,
    current_load,
    current_velocity_ned,
    norsok_spectrum,
    plot_wind_loads,
    relative_velocity,
    wind_coefficients,
    wind_load,
)

U_THESIS = 2.7  # m/s, thesis §5.1, model scale
S30 = math.sqrt(30.0)


def gusty(seed=1, **kw):
    p = dict(speed=U_THESIS, spectrum="norsok", seed=seed, duration=1000.0, scale=30.0)
    p.update(kw)
    return Wind(WindParams(**p))


# --------------------------------------------------------------------------- parameters


class TestWindParams:
    @pytest.mark.parametrize(
        "kw, field",
        [
            (dict(speed=-1.0), "wind.speed"),
            (dict(speed=20.0), "wind.speed"),  # 20*sqrt(30) = 110 m/s full scale
            (dict(direction_from=400.0), "wind.direction_from"),
            (dict(onset=-1.0), "wind.onset"),
            (dict(onset_mode="smooth"), "wind.onset_mode"),
            (dict(ramp_time=0.0), "wind.ramp_time"),
            (dict(spectrum="kaimal"), "wind.spectrum"),
            (dict(seed=-3), "wind.seed"),
            (dict(seed=1.5), "wind.seed"),
            (dict(duration=0.0), "wind.duration"),
            (dict(scale=0.5), "wind.scale"),
            (dict(dt=-0.1), "wind.dt"),
            (dict(f_max=3.0, dt=0.1), "wind.f_max"),  # > 0.2/dt
            (dict(speed=float("nan")), "wind.speed"),
            (dict(spectrum="norsok", duration=1e-3, f_max=0.5), "wind.f_max"),  # no component in band
        ],
    )
    def test_bad_value_names_field(self, kw, field):
        with pytest.raises(ConfigError) as e:
            WindParams(**kw)
        assert e.value.field == field
        assert field in str(e.value)

    def test_range_is_in_message(self):
        with pytest.raises(ConfigError, match=r"\[0.0, 10.95"):
            WindParams(speed=11.0)

    def test_dict_accepted_and_bad_type_rejected(self):
        assert Wind({"speed": 1.0}).speed_direction(5.0) == (1.0, 0.0)
        with pytest.raises(ConfigError):
            Wind(3.0)

    @pytest.mark.parametrize(
        "frm, beta",
        [(180.0, 0.0), (0.0, math.pi), (270.0, math.pi / 2), (90.0, -math.pi / 2), (225.0, math.pi / 4), (-90.0, math.pi / 2)],
    )
    def test_beta_w_is_direction_blown_to(self, frm, beta):
        assert WindParams(direction_from=frm).beta_w == pytest.approx(beta, abs=1e-12)


# --------------------------------------------------------------------------- wind in time


class TestSpeedDirection:
    def test_step_onset(self):
        w = Wind(WindParams(speed=2.7, onset=180.0))
        assert w.speed_direction(179.999) == (0.0, 0.0)
        assert w.speed_direction(180.0) == (2.7, 0.0)
        assert w.speed_direction(1e4) == (2.7, 0.0)
        assert w.onset == 180.0

    def test_ramp_onset(self):
        w = Wind(WindParams(speed=2.0, onset=10.0, onset_mode="ramp", ramp_time=4.0))
        assert w.speed_direction(9.0)[0] == 0.0
        assert w.speed_direction(11.0)[0] == pytest.approx(0.5)
        assert w.speed_direction(12.0)[0] == pytest.approx(1.0)
        assert w.speed_direction(14.0)[0] == 2.0

    def test_ramp_onset_gusty_is_scaled_series(self):
        a = gusty(onset=10.0, onset_mode="step")
        b = gusty(onset=10.0, onset_mode="ramp", ramp_time=4.0)
        assert b.speed_direction(11.0)[0] == pytest.approx(0.25 * a.speed_direction(11.0)[0], rel=1e-12)
        assert b.speed_direction(20.0) == a.speed_direction(20.0)

    def test_returns_python_floats(self):
        V, b = gusty().speed_direction(3.3)
        assert type(V) is float and type(b) is float

    def test_interpolates_by_cubic_hermite_between_grid_points(self):
        w = gusty()
        dt = w.dt_model
        i = 1234
        t0 = w.t_grid[i]
        g = w.u_grid
        assert w.speed_direction(t0)[0] == pytest.approx(g[i], rel=1e-12)
        mid = w.speed_direction(t0 + 0.5 * dt)[0]
        # Catmull-Rom at the midpoint: (g_i + g_i+1)/2 + (g_i - g_i+2 + g_i+1 - g_i-1)/16
        expected = 0.5 * (g[i] + g[i + 1]) + (g[i] - g[i + 2] + g[i + 1] - g[i - 1]) / 16.0
        assert mid == pytest.approx(expected, rel=1e-9)
        # continuous slope across a node (C1): one-sided differences agree
        h = 1e-6 * dt
        left = (w.speed_direction(t0)[0] - w.speed_direction(t0 - h)[0]) / h
        right = (w.speed_direction(t0 + h)[0] - w.speed_direction(t0)[0]) / h
        assert left == pytest.approx(right, rel=1e-3, abs=1e-6)

    def test_periodic_beyond_record(self):
        w = gusty()
        T = w.period
        for t in (0.37, 123.4, 999.0):
            assert w.speed_direction(t + T)[0] == pytest.approx(w.speed_direction(t)[0], abs=1e-6)
            assert w.speed_direction(t + 7 * T)[0] == pytest.approx(w.speed_direction(t)[0], abs=1e-6)


class TestGustSeries:
    def test_band_and_count(self):
        w = gusty()
        T_f = w.t_full[-1]
        assert T_f >= 1000.0 * S30
        df = 1.0 / T_f
        assert w.frequencies[0] == pytest.approx(df)
        assert w.frequencies[-1] <= 0.5 + 1e-12
        assert len(w.frequencies) == math.floor(0.5 * T_f + 1e-9)

    def test_mean_is_U10_over_a_period(self):
        # The components have integer numbers of cycles on the grid: their mean is 0 exactly.
        w = gusty()
        assert np.mean(w.u_grid[:-1]) == pytest.approx(U_THESIS, rel=1e-10)
        # and the interpolated signal, averaged over one period, too (trapezoid of a periodic series)
        t = np.linspace(0.0, w.period, 400001)[:-1]
        v = np.array([w.speed_direction(x)[0] for x in t])
        assert np.mean(v) == pytest.approx(U_THESIS, rel=2e-3)

    def test_variance_is_parseval_and_close_to_spectrum_integral(self):
        w = gusty()
        var = np.var(w.u_full[:-1])
        assert var == pytest.approx(0.5 * np.sum(w.amplitudes**2), rel=1e-10)
        U0 = U_THESIS * S30
        df = w.frequencies[0]
        expect, _ = integrate.quad(lambda f: norsok_spectrum(f, U0), 0.5 * df, w.frequencies[-1] + 0.5 * df, limit=400)
        assert var == pytest.approx(expect, rel=0.01)
        # model-scale variance is the full-scale one / lambda
        assert np.var(w.u_grid[:-1]) == pytest.approx(var / 30.0, rel=1e-12)

    def test_spectrum_closed_form_values(self):
        # S(f -> 0) = 320 (U0/10)^2 at z = 10 m; at f~ = 1 the denominator is 2^(5/(3n)).
        assert norsok_spectrum(1e-40, 10.0) == pytest.approx(320.0, rel=1e-6)
        n = 0.468
        assert norsok_spectrum(1.0 / 172.0, 10.0) == pytest.approx(320.0 / 2 ** (5 / (3 * n)), rel=1e-12)

    def test_welch_matches_froude_mapped_spectrum_at_model_scale(self):
        # model scale: u_m = u_f/s, t_m = t_f/s  =>  S_m(f_m) = S_f(f_m/s) / s^3
        w = gusty(seed=7)
        fs = 1.0 / w.dt_model
        f, P = signal.welch(w.u_grid[:-1], fs=fs, nperseg=4096)
        U0 = U_THESIS * S30
        S_m = norsok_spectrum(np.maximum(f, 1e-12) / S30, U0) / S30**3
        f_lo = 8.0 * fs / 4096  # a few Welch bins above 0 (window leakage of the mean)
        f_hi = 0.8 * 0.5 * S30  # 80 % of the model-scale f_max
        edges = np.geomspace(f_lo, f_hi, 9)  # 8 log-spaced bands over the resolved band
        for lo, hi in zip(edges[:-1], edges[1:]):
            m = (f >= lo) & (f < hi)
            ratio = np.trapezoid(P[m], f[m]) / np.trapezoid(S_m[m], f[m])
            assert 0.85 < ratio < 1.15, (lo, hi, ratio)  # seen: 0.94-1.06 over 5 seeds

    def test_same_seed_same_series_bit_for_bit(self):
        a, b = gusty(seed=42), gusty(seed=42)
        assert np.array_equal(a.u_grid, b.u_grid)
        assert np.array_equal(a.phases, b.phases)
        assert a.speed_direction(333.3) == b.speed_direction(333.3)

    def test_different_seed_different_series(self):
        a, b = gusty(seed=42), gusty(seed=43)
        assert not np.array_equal(a.u_grid, b.u_grid)
        assert np.max(np.abs(a.u_grid - b.u_grid)) > 0.1  # m/s: not a rounding difference
        assert np.array_equal(a.amplitudes, b.amplitudes)  # same spectrum

    def test_froude_mapping_is_exact(self):
        model = gusty(seed=5, duration=300.0)
        full = Wind(
            WindParams(speed=U_THESIS * S30, spectrum="norsok", seed=5, duration=300.0 * S30, scale=1.0,
                       direction_from=180.0)
        )
        assert np.array_equal(model.u_full, full.u_grid)
        assert np.array_equal(model.t_full, full.t_grid)
        assert np.array_equal(model.u_grid, full.u_grid / S30)
        assert np.array_equal(model.t_grid, full.t_grid / S30)
        # and the evaluator: u_m(t_f/s) = u_f(t_f)/s
        for t_f in (12.3, 777.7, 1500.0):
            assert model.speed_direction(t_f / S30)[0] == pytest.approx(full.speed_direction(t_f)[0] / S30, rel=1e-9)

    def test_constant_wind_has_no_series(self):
        w = Wind(WindParams(speed=2.7))
        assert w.u_grid is None and w.period == math.inf


# --------------------------------------------------------------------------- loads


def q(V):
    return 0.5 * RHO_AIR * V * V


class TestWindLoad:
    W = CS3_WINDAGE

    def test_head_wind_pushes_astern_no_side_force(self):
        # heading north, wind from north blows to south: beta_w = pi
        X, Y, N = wind_load(3.0, math.pi, 0.0, 0.0, 0.0, self.W)
        assert X == pytest.approx(-q(3.0) * 0.55 * self.W.A_Fw, rel=1e-12)
        assert Y == 0.0 or abs(Y) < 1e-15
        assert abs(N) < 1e-15

    def test_stern_wind_pushes_ahead(self):
        X, Y, N = wind_load(3.0, 0.0, 0.0, 0.0, 0.0, self.W)
        assert X == pytest.approx(q(3.0) * 0.80 * self.W.A_Fw, rel=1e-12)
        assert abs(Y) < 1e-15 and abs(N) < 1e-15

    def test_beam_wind_pushes_downwind_closed_form(self):
        # heading north; wind from east (from starboard) blows west: beta_w = -pi/2
        X, Y, N = wind_load(3.0, -math.pi / 2, 0.0, 0.0, 0.0, self.W)
        assert Y == pytest.approx(-q(3.0) * 0.90 * self.W.A_Lw, rel=1e-12)  # den = 1 at 90 deg
        assert abs(X) < 1e-12
        assert N == pytest.approx(Y * self.W.s_L, rel=1e-12)  # lever s_L at beam wind
        Xp, Yp, Np = wind_load(3.0, math.pi / 2, 0.0, 0.0, 0.0, self.W)  # from port
        assert Yp == pytest.approx(-Y, rel=1e-12) and Np == pytest.approx(-N, rel=1e-12)

    @pytest.mark.parametrize("gamma_deg", [5.0, 30.0, 45.0, 60.0, 89.0, 91.0, 120.0, 150.0, 179.0])
    def test_mirror_port_starboard(self, gamma_deg):
        # wind from angle a to starboard vs a to port (heading north): X equal, Y and N opposite
        a = math.radians(gamma_deg)
        b_stbd = _wrap(a + math.pi)  # from bearing +a blows to a + pi
        b_port = _wrap(-a + math.pi)
        Xs, Ys, Ns = wind_load(2.0, b_stbd, 0.0, 0.0, 0.0, self.W)
        Xp, Yp, Np = wind_load(2.0, b_port, 0.0, 0.0, 0.0, self.W)
        assert Xs == pytest.approx(Xp, rel=1e-12)
        assert Ys == pytest.approx(-Yp, rel=1e-12)
        assert Ns == pytest.approx(-Np, rel=1e-12, abs=1e-15)
        assert Ys < 0.0  # from starboard: pushed to port

    def test_starboard_bow_wind_turns_bow_to_port(self):
        X, Y, N = wind_load(2.0, _wrap(math.radians(45.0) + math.pi), 0.0, 0.0, 0.0, self.W)
        assert X < 0 and Y < 0 and N < 0
        X, Y, N = wind_load(2.0, _wrap(math.radians(135.0) + math.pi), 0.0, 0.0, 0.0, self.W)
        assert X > 0 and Y < 0 and N > 0  # starboard quarter: stern pushed to port

    def test_thesis_wind_pushes_vessel_at_quay_to_port(self):
        # thesis §5.3.2: from south, psi = pi/2 -> pushed in NED +x, body -y
        beta = WindParams(direction_from=180.0).beta_w
        X, Y, N = wind_load(U_THESIS, beta, math.pi / 2, 0.0, 0.0, self.W)
        assert Y < -0.9 and abs(X) < 1e-12
        c, s = math.cos(math.pi / 2), math.sin(math.pi / 2)
        F_north = c * X - s * Y
        assert F_north > 0.9

    def test_quadratic_in_speed(self):
        a = wind_load(1.0, 0.7, 0.2, 0.0, 0.0, self.W)
        b = wind_load(2.0, 0.7, 0.2, 0.0, 0.0, self.W)
        assert b == pytest.approx(tuple(4.0 * x for x in a), rel=1e-12)

    def test_relative_wind(self):
        # moving with the wind at its speed: no load; moving ahead in calm air = head wind
        assert wind_load(2.0, 0.3, 0.3, 2.0, 0.0, self.W) == pytest.approx((0.0, 0.0, 0.0), abs=1e-14)
        assert wind_load(0.0, 0.0, 0.0, 0.0, 0.0, self.W) == (0.0, 0.0, 0.0)
        assert wind_load(0.0, 0.0, 1.1, 1.5, 0.0, self.W) == pytest.approx(
            wind_load(1.5, 1.1 + math.pi, 1.1, 0.0, 0.0, self.W), rel=1e-12)

    def test_continuous_at_beam(self):
        # CD_lAF switches head -> stern at |gamma| = 90 deg; the load must not jump
        e = 1e-9
        a = wind_load(2.0, -math.pi / 2 + e, 0.0, 0.0, 0.0, self.W)
        b = wind_load(2.0, -math.pi / 2 - e, 0.0, 0.0, 0.0, self.W)
        assert a == pytest.approx(b, abs=1e-7)

    def test_vectorised_coefficients_agree(self):
        g = np.linspace(-math.pi, math.pi, 37)
        CX, CY, CN = wind_coefficients(g, self.W)
        for gi, cx, cy, cn in zip(g, CX, CY, CN):
            # gamma_rw = -atan2(v_rw, u_rw): at rest, wind blowing to beta_w = psi + pi + gamma... choose
            # u_rw = cos g, v_rw = -sin g by moving the vessel in calm air
            X, Y, N = wind_load(0.0, 0.0, 0.0, math.cos(gi), -math.sin(gi), self.W)
            assert X == pytest.approx(q(1.0) * cx * self.W.A_Fw, abs=1e-13)
            assert Y == pytest.approx(q(1.0) * cy * self.W.A_Lw, abs=1e-13)
            assert N == pytest.approx(q(1.0) * cn * self.W.A_Lw * self.W.L_oa, abs=1e-13)

    @settings(max_examples=300, deadline=None)
    @given(
        V=st.floats(0.0, 30.0),
        beta=st.floats(-math.pi, math.pi),
        psi=st.floats(-4.0, 4.0),
        u=st.floats(-3.0, 3.0),
        v=st.floats(-3.0, 3.0),
        rot=st.floats(-10.0, 10.0),
    )
    def test_rotating_whole_setup_leaves_body_loads_unchanged(self, V, beta, psi, u, v, rot):
        a = wind_load(V, beta, psi, u, v, self.W)
        b = wind_load(V, beta + rot, psi + rot, u, v, self.W)
        scale = q(V + 4.5) * (self.W.A_Lw * self.W.L_oa + 1.0)
        for x, y in zip(a, b):
            assert abs(x - y) <= 1e-9 * scale

    @settings(max_examples=200, deadline=None)
    @given(V=st.floats(0.1, 20.0), beta=st.floats(-math.pi, math.pi), psi=st.floats(-math.pi, math.pi))
    def test_force_never_pushes_upwind(self, V, beta, psi):
        # the force component along the wind direction is >= 0 for a vessel at rest
        # (the cross-wind part may be either sign; Blendermann's model is a drag model)
        X, Y, _ = wind_load(V, beta, psi, 0.0, 0.0, self.W)
        wx, wy = math.cos(beta - psi), math.sin(beta - psi)  # wind direction in body axes
        assert X * wx + Y * wy >= -1e-12


def _wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


class TestCalibration:
    def peaks(self, W, U=U_THESIS):
        psi = np.linspace(0.0, 2 * math.pi, 36001)
        beta = WindParams(direction_from=180.0).beta_w
        L = np.array([wind_load(U, beta, p, 0.0, 0.0, W) for p in psi])
        return np.max(np.abs(L), axis=0)

    def test_cs3_peaks_near_one_newton_as_thesis_fig_5_4(self):
        pX, pY, _ = self.peaks(CS3_WINDAGE)
        assert 0.8 < pX < 1.2 and 0.8 < pY < 1.2
        assert pX > 1.0 > pY  # "just above 1 N in x, below 1 N in y"
        assert pX == pytest.approx(1.05, rel=2e-3) and pY == pytest.approx(0.95, rel=2e-3)

    def test_calibration_reproduces_preset(self):
        w = calibrate_windage(U_THESIS, 1.05, 0.95, CS3_WINDAGE.replace(A_Fw=0.1, A_Lw=0.5))
        assert w.A_Fw == pytest.approx(CS3_WINDAGE.A_Fw, abs=1e-4)
        assert w.A_Lw == pytest.approx(CS3_WINDAGE.A_Lw, abs=1e-4)
        pX, pY, _ = self.peaks(w)
        assert pX == pytest.approx(1.05, rel=1e-4) and pY == pytest.approx(0.95, rel=1e-4)

    def test_peaks_scale_with_speed_squared(self):
        p1 = self.peaks(CS3_WINDAGE, 2.7)
        p2 = self.peaks(CS3_WINDAGE, 5.4)
        assert p2 == pytest.approx(4 * p1, rel=1e-9)


class TestWindageParams:
    @pytest.mark.parametrize(
        "kw, field",
        [
            (dict(A_Fw=0.0), "windage.A_Fw"),
            (dict(A_Lw=-1.0), "windage.A_Lw"),
            (dict(L_oa=0.0), "windage.L_oa"),
            (dict(s_L=2.0), "windage.s_L"),
            (dict(CD_t=0.0), "windage.CD_t"),
            (dict(delta=1.5), "windage.delta"),
            (dict(rho_a=0.0), "windage.rho_a"),
            (dict(CD_lAF_stern="x"), "windage.CD_lAF_stern"),
        ],
    )
    def test_bad_value_names_field(self, kw, field):
        with pytest.raises(ConfigError) as e:
            CS3_WINDAGE.replace(**kw)
        assert e.value.field == field


class TestCurrent:
    def test_velocity_ned(self):
        assert current_velocity_ned(1.0, 90.0) == pytest.approx((0.0, 1.0), abs=1e-15)
        assert CurrentParams(0.5, 180.0).velocity_ned() == pytest.approx((-0.5, 0.0), abs=1e-15)

    def test_relative_velocity(self):
        # drifting with the current: zero relative velocity, at any heading
        for psi in (0.0, 0.7, -2.0):
            vc = current_velocity_ned(0.3, 40.0)
            c, s = math.cos(psi), math.sin(psi)
            u, v = c * vc[0] + s * vc[1], -s * vc[0] + c * vc[1]  # R^T v_c
            assert relative_velocity(u, v, psi, *vc) == pytest.approx((0.0, 0.0), abs=1e-15)
        # heading east, current to the north: the water flows to port, so relative to it a vessel
        # at rest moves to starboard
        ur, vr = relative_velocity(0.0, 0.0, math.pi / 2, 0.2, 0.0)
        assert ur == pytest.approx(0.0, abs=1e-15) and vr == pytest.approx(0.2)

    def test_current_load_is_the_damping_difference_in_the_plant_and_the_controller(self):
        """One formula, D(nu) nu - D(nu_r) nu_r: the plant's load on the vessel (thrust + wind + it)
        and the controller's estimate of it are current_load, bit for bit."""
        from docking import closed_loop, scenario
        from docking.layout import PLANT_STATE as PS
        from docking.supervisor import CTRL_INPUT
        loop = closed_loop.build(scenario.load("s1_unb1_reset05", {"current.speed": 0.05,
                                                                   "current.direction_to": 30.0}))
        plant, est = loop.plant, loop.controller.env_load
        hydro = plant.quay.vd.hydro
        rng = np.random.default_rng(8)
        for _ in range(30):
            u, v, r = (float(a) for a in rng.normal(0.0, 0.1, 3))
            psi = float(rng.uniform(-4.0, 4.0))
            xl = [0.0] * len(plant.state_names)
            for k, val in zip(("N", "E", "psi", "u_b", "v_b", "r_b", "tau_X", "tau_Y", "tau_N"),
                              (3.0 + rng.normal(), 5.0 + rng.normal(), psi, u, v, r, *rng.normal(0.0, 2.0, 3))):
                xl[PS.index(k)] = float(val)
            w = plant.wind_body(xl)
            tau = xl[PS.tau_X], xl[PS.tau_Y], xl[PS.tau_N]
            assert plant._ext(xl) == current_load(hydro, u, v, r, psi, *plant.current_at(xl),
                                                  base=(tau[0] + w[0], tau[1] + w[1], tau[2] + w[2]))
            ul = [0.0] * len(CTRL_INPUT)
            for k, val in zip(("u_b", "v_b", "r_b", "psi"), (u, v, r, psi)):
                ul[CTRL_INPUT.index(k)] = val
            load = current_load(hydro, u, v, r, psi, *plant.current)
            assert est(ul) == load and load != (0.0, 0.0, 0.0)
            ur, vr = relative_velocity(u, v, psi, *plant.current)
            h0, h1 = hydro(u, v, r), hydro(ur, vr, r)
            assert load == pytest.approx([h0[k] - h1[k] for k in range(3)], rel=1e-12, abs=1e-15)
        # drifting with the current (no velocity through the water): no damping difference left but
        # the vessel's own, D(nu) nu; at rest over ground the current pushes it along its direction
        v_cN, v_cE = plant.current
        psi = 0.7
        u, v = v_cN * math.cos(psi) + v_cE * math.sin(psi), -v_cN * math.sin(psi) + v_cE * math.cos(psi)
        assert current_load(hydro, u, v, 0.0, psi, v_cN, v_cE) == pytest.approx(hydro(u, v, 0.0), abs=1e-15)
        rest = current_load(hydro, 0.0, 0.0, 0.0, 0.0, v_cN, v_cE)           # heading north
        assert rest[0] > 0.0 and rest[1] > 0.0                                # current to 30 deg: N and E

    def test_bad_values(self):
        with pytest.raises(ConfigError, match="current.speed"):
            CurrentParams(-1.0, 0.0)
        with pytest.raises(ConfigError, match="current.direction_to"):
            CurrentParams(1.0, 1000.0)


def test_plot_wind_loads(tmp_path):
    p = tmp_path / "w.png"
    fig = plot_wind_loads(p)
    assert p.stat().st_size > 10_000
    ax = fig.axes[0]
    y = ax.lines[1].get_ydata()
    assert np.max(np.abs(y)) == pytest.approx(0.95, rel=0.01)
