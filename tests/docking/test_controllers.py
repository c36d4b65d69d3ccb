"""Tests of docking.controllers: DP (2.14)-(2.18), berthing (4.2)-(4.6), unberthing (4.7)-(4.10), guards."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from docking import controllers as C
from docking.errors import ConfigError
from docking.reference import ReferenceParams, reference_rhs, settled_state

# Cybership 3 linear model (docs/references.md)
M = np.array([[97.52, 0, 0], [0, 163.50, -12.68], [0, -12.68, 42.95]])
D = np.array([[6.909, 0, 0], [0, 22.83, -4.717], [0, -1.560, 23.09]])
TAU_MAX = np.array([10.0, 10.0, 12.0])
CORNER = [((3.0, 5.0), 0.0), ((3.0, 5.0), math.pi / 2)]
WALLS = C.prepare_walls(CORNER)


def rot(psi):
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def same_poles(got, want, atol=1e-4):
    """Multiset equality of complex poles (robust to ordering of near-equal values)."""
    key = lambda z: (round(z.real, 5), round(z.imag, 5))
    got = sorted(np.asarray(got, complex), key=key)
    want = sorted(np.asarray(want, complex), key=key)
    np.testing.assert_allclose(got, want, atol=atol)


def closed_loop_matrix(g):
    """Linear closed loop at fixed heading 0: states (x, v, z), x' = v, z' = x, M v' = -D v + tau."""
    Kp, Kd, Ki = (np.array(k) for k in (g.Kp, g.Kd, g.Ki))
    Minv = np.linalg.inv(M)
    Z, I = np.zeros((3, 3)), np.eye(3)
    return np.block([
        [Z, I, Z],
        [-Minv @ Kp, -Minv @ (D + Kd), -Minv @ Ki],
        [I, Z, Z],
    ])


class TestDPGains:
    @pytest.mark.parametrize("w, z", [(0.3, 1.0), (0.2, 0.7), (0.5, 0.9)])
    def test_fossen_rule_poles(self, w, z):
        """Kp = M w^2, Kd = 2 z w M - D, Ki = w/10 Kp: poles are the roots of s^3 + 2zw s^2 + w^2 s + w^3/10."""
        g = C.dp_gains(M, D, w, z)
        np.testing.assert_allclose(np.array(g.Kp), M * w ** 2)
        np.testing.assert_allclose(np.array(g.Kd), 2 * z * w * M - D)
        np.testing.assert_allclose(np.array(g.Ki), w / 10 * M * w ** 2)
        eig = np.linalg.eigvals(closed_loop_matrix(g))
        same_poles(eig, np.repeat(np.roots([1, 2 * z * w, w ** 2, w ** 3 / 10]), 3))

    def test_fossen_rule_without_integral_gives_designed_w_zeta(self):
        w, z = 0.3, 0.8
        g = C.dp_gains(M, D, w, z)
        g0 = C.DPGains(g.Kp, g.Kd, np.zeros((3, 3)), g.M, g.D)
        eig = np.linalg.eigvals(closed_loop_matrix(g0))
        nonzero = eig[np.abs(eig) > 1e-9]
        want = np.roots([1, 2 * z * w, w ** 2])
        for e in nonzero:
            assert np.min(np.abs(want - e)) < 1e-4

    @pytest.mark.parametrize("w, z", [(0.3, 1.0), (0.25, 0.6)])
    def test_exact_method_places_designed_poles(self, w, z):
        g = C.dp_gains(M, D, w, z, method="exact")
        eig = np.linalg.eigvals(closed_loop_matrix(g))
        designed = np.r_[np.roots([1, 2 * z * w, w ** 2]), -w / 10]
        same_poles(eig, np.repeat(designed, 3))

    def test_per_dof_decoupled(self):
        """Diagonal plant, per-DOF omega: each DOF has its own designed poles."""
        Md, Dd = np.diag([100.0, 150.0, 40.0]), np.diag([7.0, 20.0, 25.0])
        ws, zs = (0.3, 0.2, 0.5), (1.0, 0.7, 0.9)
        g = C.dp_gains(Md, Dd, ws, zs, method="exact")
        for i in range(3):
            kp, kd, ki = g.Kp[i][i], g.Kd[i][i], g.Ki[i][i]
            poles = np.roots([Md[i, i], Dd[i, i] + kd, kp, ki])
            same_poles(poles, np.r_[np.roots([1, 2 * zs[i] * ws[i], ws[i] ** 2]), -ws[i] / 10], 1e-6)

    @pytest.mark.parametrize(
        "kwargs, field",
        [
            (dict(omega_n=-0.3), "control.omega_n[0]"),
            (dict(zeta=(1, 0, 1)), "control.zeta[1]"),
            (dict(method="lqr"), "control.method"),
        ],
    )
    def test_bad_params(self, kwargs, field):
        with pytest.raises(ConfigError) as e:
            C.dp_gains(M, D, **kwargs)
        assert e.value.field == field

    def test_bad_matrix(self):
        with pytest.raises(ConfigError) as e:
            C.dp_gains(np.eye(2), D)
        assert e.value.field == "vessel.M"


class TestDPLaw:
    g = C.dp_gains(M, D, 0.3, 1.0)

    @pytest.mark.parametrize("psi", [0.0, math.pi / 2, -2.0, math.pi])
    def test_proportional_term_points_to_the_desired_position(self, psi):
        """Body-frame error R^T(psi)(eta - eta_d) (2.14): the P force, seen in NED, pulls towards eta_d."""
        g = C.DPGains(np.diag([8.0, 8.0, 4.0]), np.zeros((3, 3)), np.zeros((3, 3)), M, D)
        eta = (1.0, 0.0, psi)  # 1 m North of the desired point
        tau, ff = C.dp_terms(g, eta, (0, 0, 0), (0.0, 0.0, psi), (0, 0, 0), (0, 0, 0), (0, 0, 0))
        f_ned = rot(psi) @ np.array(tau)
        np.testing.assert_allclose(f_ned, [-8.0, 0.0, 0.0], atol=1e-12)
        assert ff == (0.0, 0.0, 0.0)

    def test_heading_error_wrapped(self):
        g = C.DPGains(np.diag([1.0, 1.0, 4.0]), np.zeros((3, 3)), np.zeros((3, 3)), M, D)
        tau = C.dp_control(g, (0, 0, math.radians(350)), (0, 0, 0), (0, 0, math.radians(10)),
                           (0, 0, 0), (0, 0, 0), (0, 0, 0))
        assert tau[2] == pytest.approx(4.0 * math.radians(20))  # turn +20 deg, not -340

    def test_integrator_frozen_outside_dp(self):
        eta, eta_d = (1.0, 2.0, math.radians(350)), (0.5, 2.5, math.radians(10))
        assert C.integrator_derivative(eta, eta_d, False) == (0.0, 0.0, 0.0)
        d = C.integrator_derivative(eta, eta_d, True)
        assert d == pytest.approx((0.5, -0.5, math.radians(-20)))

    def test_integral_is_ned_and_rotated(self):
        """A NED integral (e.g. a constant northward bias learnt) gives a NED-fixed force at any heading."""
        g = C.DPGains(np.zeros((3, 3)), np.zeros((3, 3)), np.diag([2.0, 2.0, 0.0]), M, D)
        for psi in (0.0, 1.0, math.pi / 2, 3.0):
            tau = C.dp_control(g, (0, 0, psi), (0, 0, 0), (0, 0, psi), (0, 0, 0), (0, 0, 0), (1.0, 0.0, 0.0))
            np.testing.assert_allclose(rot(psi) @ np.array(tau), [-2.0, 0.0, 0.0], atol=1e-12)

    def test_zero_pid_when_tracking(self):
        eta_d, deta_d = (1.0, 2.0, 0.7), (0.1, -0.05, 0.02)
        nu = tuple(rot(0.7).T @ np.array(deta_d))
        pid, ff = C.dp_terms(self.g, eta_d, nu, eta_d, deta_d, (0.01, 0.0, 0.0), (0, 0, 0))
        assert pid == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)

    def test_feedforward_cancels_plant(self):
        """With zero PID gains, tau_ff = M nu_d' + D nu_d makes the nonlinear-kinematics plant
        (2.5)-(2.6) follow a turning reference exactly when it starts on it."""
        g = C.DPGains(np.zeros((3, 3)), np.zeros((3, 3)), np.zeros((3, 3)), M, D)
        rp = ReferenceParams(omega_n=(0.05, 0.05, 0.1), zeta=1.0)
        r = (3.0, 5.0, math.pi / 2)
        Minv = np.linalg.inv(M)

        def f(t, x):
            eta, nu, ref = x[0:3], x[3:6], x[6:15]
            tau = C.dp_control(g, eta, nu, ref[0:3], ref[3:6], ref[6:9], (0, 0, 0))
            deta = rot(eta[2]) @ nu
            dnu = Minv @ (np.array(tau) - D @ nu)
            return np.r_[deta, dnu, reference_rhs(rp, r, ref)]

        sol = solve_ivp(f, (0, 150), np.zeros(15), rtol=1e-10, atol=1e-12, max_step=1.0)
        err = np.abs(sol.y[0:3] - sol.y[6:9])
        assert np.max(err) < 1e-6
        assert sol.y[2, -1] == pytest.approx(math.pi / 2, abs=0.01)  # it really turned


class TestBerthing:
    P = C.BerthingParams(b_max=1.0, ramp_time=10.0)

    @pytest.mark.parametrize("t, b", [(-1.0, 0.0), (0.0, 0.0), (2.5, 0.25), (5.0, 0.5), (10.0, 1.0), (50.0, 1.0)])
    def test_ramp_linear_reaching_bmax_at_T(self, t, b):
        f = C.bias_ned(t, WALLS, self.P)
        assert f == pytest.approx((b, b, 0.0))  # into wall N = 3 (+N) and wall E = 5 (+E)

    @pytest.mark.parametrize("beta", [0.0, math.pi / 2, math.pi, -math.pi / 2, 0.7])
    def test_bias_points_into_each_wall(self, beta):
        walls = [((0.0, 0.0), beta)]
        f = C.bias_ned(20.0, walls, self.P)
        # moving along the bias increases penetration of that wall
        p0 = -C.wall_distances((0.0, 0.0, 0.0), walls)[0]
        p1 = -C.wall_distances((f[0], f[1], 0.0), walls)[0]
        assert p1 - p0 == pytest.approx(1.0)

    @pytest.mark.parametrize("psi", [0.0, math.pi / 2, math.pi, 2.0, -1.0])
    def test_body_rotation_matches_4_5_and_4_6(self, psi):
        t = 4.0
        tau = C.berthing_force(t, psi, (0.0, 0.0, 0.0), WALLS, self.P)
        bN = 1.0 * t / 10.0
        b1, b2 = 0.0, math.pi / 2
        assert tau[0] == pytest.approx(bN * (math.cos(b1 - psi) + math.cos(b2 - psi)))
        assert tau[1] == pytest.approx(bN * (math.sin(b1 - psi) + math.sin(b2 - psi)))
        assert tau[2] == 0.0

    @pytest.mark.parametrize("psi", [0.0, math.pi / 2, 2.5])
    def test_frozen_dp_force_held_in_ned(self, psi):
        psi_b = math.pi / 2
        tau_dp = (0.06, -0.16, 0.02)
        frozen = C.to_ned(tau_dp, psi_b)
        tau = C.berthing_force(100.0, psi, frozen, WALLS, self.P)
        f_ned = rot(psi) @ np.array(tau)
        want = rot(psi_b) @ np.array(tau_dp) + np.array([1.0, 1.0, 0.0])
        np.testing.assert_allclose(f_ned, want, atol=1e-12)
        # at the berthing heading itself, the frozen part is exactly the DP output
        t0 = C.berthing_force(0.0, psi_b, frozen, WALLS, self.P)
        assert t0 == pytest.approx(tau_dp)

    def test_yaw_moment_override(self):
        tau = C.berthing_force(3.0, 1.0, (0.1, 0.2, 0.3), WALLS, self.P, yaw_moment=-0.05)
        assert tau[2] == -0.05

    def test_ned_body_roundtrip(self):
        v = (0.3, -1.2, 0.4)
        assert C.to_body(C.to_ned(v, 1.1), 1.1) == pytest.approx(v)

    @pytest.mark.parametrize(
        "kwargs, field",
        [(dict(b_max=-1), "berthing.bias"), (dict(ramp_time=0), "berthing.ramp_time")],
    )
    def test_bad_params(self, kwargs, field):
        with pytest.raises(ConfigError) as e:
            C.BerthingParams(**kwargs)
        assert e.value.field == field


class TestUnberthing:
    P = C.BerthingParams()

    def tau_b(self):
        frozen = C.to_ned((0.06, -0.16, 0.02), math.pi / 2)
        return C.berthing_force_ned(100.0, frozen, WALLS, self.P)

    @pytest.mark.parametrize("psi", [math.pi / 2, 2.2, math.pi])
    def test_unb2_force_away_from_each_wall(self, psi):
        tau = C.unberthing_force(psi, self.tau_b())
        f_ned = rot(psi) @ np.array(tau)
        for w in WALLS:
            assert f_ned[0] * w[2] + f_ned[1] * w[3] < -1.0  # away from the wall, > the 1 N bias
        np.testing.assert_allclose(f_ned[:2], -np.array(self.tau_b()[:2]), atol=1e-12)

    def test_unb2_body_x_changes_sign_when_turning(self):
        """Thesis Fig. 5.14: turning pi/2 -> pi makes the body-x unberthing force go negative -> positive."""
        assert C.unberthing_force(math.pi / 2, self.tau_b())[0] < 0
        assert C.unberthing_force(math.pi, self.tau_b())[0] > 0

    @pytest.mark.parametrize("accuracy", [1.0, 0.5, 0.0])
    @pytest.mark.parametrize("psi", [math.pi / 2, 2.5])
    def test_wind_feedforward_sign_is_physical(self, accuracy, psi):
        """Wind grown towards the quay (North, onto wall N = 3) since berthing: with the feed-forward,
        the net force (thrust + wind) away from that wall is larger than without, by accuracy x increase."""
        psi_b = math.pi / 2
        wind_berth_body = (0.0, 0.0, 0.0)  # calm at berthing (thesis scenario 2)
        wind_now_ned = np.array([0.9, 0.1, 0.0])  # now blowing onto the quay
        wind_now_body = tuple(rot(psi).T @ wind_now_ned)
        ffp = C.WindFeedforwardParams(enabled=True, accuracy=accuracy)
        w_b = C.wind_load_estimate(wind_berth_body, psi_b, ffp)
        w_u = C.wind_load_estimate(wind_now_body, psi, ffp)
        ff = C.wind_feedforward_ned(w_u, w_b)
        without = rot(psi) @ np.array(C.unberthing_force(psi, self.tau_b())) + wind_now_ned
        with_ff = rot(psi) @ np.array(C.unberthing_force(psi, self.tau_b(), ff)) + wind_now_ned
        away = np.array([-1.0, 0.0, 0.0])  # away from wall N = 3
        assert with_ff @ away - without @ away == pytest.approx(accuracy * 0.9)
        if accuracy == 1.0:  # the change of wind is cancelled exactly (thesis 6.2)
            np.testing.assert_allclose(with_ff[:2], -np.array(self.tau_b()[:2]), atol=1e-12)

    def test_wind_from_land_reduces_force(self):
        ff = C.wind_feedforward_ned((-0.5, 0.0, 0.0), (0.0, 0.0, 0.0))  # now blowing off the quay
        base = C.to_ned(C.unberthing_force(0.0, self.tau_b()), 0.0)
        less = C.to_ned(C.unberthing_force(0.0, self.tau_b(), ff), 0.0)
        assert -less[0] < -base[0]

    def test_constant_sensor_bias_cancels(self):
        ffp = C.WindFeedforwardParams(enabled=True, accuracy=1.0, bias=(0.3, -0.2, 0.0))
        w_b = C.wind_load_estimate((0.0, 0.0, 0.0), 1.0, ffp)
        w_u = C.wind_load_estimate((0.0, 0.0, 0.0), 2.0, ffp)
        assert C.wind_feedforward_ned(w_u, w_b) == pytest.approx((0.0, 0.0, 0.0))

    def test_wind_load_estimate_is_the_rotated_load(self):
        """w_hat^N = accuracy * R(psi) tau_w + bias: a load ahead on a vessel heading east acts east,
        one to starboard acts south; the moment is not rotated."""
        ffp = C.WindFeedforwardParams(accuracy=0.5, bias=(0.1, -0.2, 0.3))
        east = C.wind_load_estimate((2.0, 0.0, 1.0), math.pi / 2, ffp)
        assert east == pytest.approx((0.1, -0.2 + 1.0, 0.3 + 0.5), abs=1e-15)
        south = C.wind_load_estimate((0.0, 2.0, 0.0), math.pi / 2, ffp)
        assert south == pytest.approx((0.1 - 1.0, -0.2, 0.3), abs=1e-15)
        rng = np.random.default_rng(5)
        for _ in range(50):                  # |R tau| = |tau| in the plane, whatever the heading
            load = tuple(float(v) for v in rng.normal(0.0, 3.0, 3))
            w = C.wind_load_estimate(load, float(rng.uniform(-7.0, 7.0)), C.WindFeedforwardParams())
            assert math.hypot(w[0], w[1]) == pytest.approx(math.hypot(load[0], load[1]), rel=1e-14)

    def test_yaw_override(self):
        assert C.unberthing_force(1.0, self.tau_b(), yaw_moment=0.4)[2] == 0.4
        assert C.unberthing_force(1.0, self.tau_b())[2] == pytest.approx(-self.tau_b()[2])

    @pytest.mark.parametrize(
        "kwargs, field",
        [
            (dict(accuracy=-0.1), "unberthing.feedforward_accuracy"),
            (dict(enabled="yes"), "unberthing.wind_feedforward"),
            (dict(bias=(0, 0)), "unberthing.feedforward_bias"),
        ],
    )
    def test_bad_params(self, kwargs, field):
        with pytest.raises(ConfigError) as e:
            C.WindFeedforwardParams(**kwargs)
        assert e.value.field == field


class TestResetTarget:
    @pytest.mark.parametrize("d", [0.5, 0.1])
    @pytest.mark.parametrize("pos", [(3.0, 5.0), (2.97, 4.99), (3.01, 4.9)])
    def test_corner_reset_per_table_5_1(self, d, pos):
        t = C.reset_target((pos[0], pos[1], 1.55), CORNER, d)
        assert t == pytest.approx((3.0 - d, 5.0 - d, 1.55))

    def test_heading_option(self):
        assert C.reset_target((3, 5, 1.55), CORNER, 0.5, heading=math.pi / 2)[2] == math.pi / 2

    def test_single_wall_keeps_along_wall_coordinate(self):
        t = C.reset_target((3.0, 2.0, 0.0), [((3.0, 5.0), 0.0)], 0.5)
        assert t == pytest.approx((2.5, 2.0, 0.0))

    @given(st.floats(-math.pi, math.pi), st.floats(0.0, 1.0))
    def test_any_wall_orientation_gives_the_distance(self, beta, d):
        walls = [((1.0, -2.0), beta), ((1.0, -2.0), beta + math.pi / 3)]
        t = C.reset_target((1.0, -2.0, 0.0), walls, d)
        assert C.wall_distances(t, walls) == pytest.approx((d, d), abs=1e-9)

    def test_bad_distance(self):
        with pytest.raises(ConfigError) as e:
            C.reset_target((3, 5, 0), CORNER, -0.5)
        assert e.value.field == "unberthing.reset_distance"

    def test_jump_map_with_reference(self):
        x = settled_state(C.reset_target((3.0, 5.0, math.pi / 2), CORNER, 0.5))
        assert x == pytest.approx((2.5, 4.5, math.pi / 2, 0, 0, 0, 0, 0, 0))


class TestGuards:
    def test_wall_distances(self):
        assert C.wall_distances((2.0, 4.5, 0.0), CORNER) == pytest.approx((1.0, 0.5))
        assert C.wall_distances((3.1, 4.5, 0.0), CORNER)[0] == pytest.approx(-0.1)  # penetration

    @pytest.mark.parametrize(
        "pos, sw1, sw2",
        [
            ((2.9, 4.9), +1, +1),   # at the quay: neither
            ((2.4, 4.9), -1, +1),   # N wall cleared by 0.6 m, E not: SW1 only
            ((2.9, 4.3), -1, +1),   # E wall cleared: SW1 only
            ((2.4, 4.4), -1, -1),   # both
        ],
    )
    def test_sw1_sw2_signs(self, pos, sw1, sw2):
        eta = (pos[0], pos[1], 1.6)
        assert np.sign(C.sw1_guard(eta, WALLS, 0.5)) == sw1
        assert np.sign(C.sw2_guard(eta, WALLS, 0.5)) == sw2
        assert C.handover_guard(eta, CORNER, 0.5, "SW1") == C.sw1_guard(eta, WALLS, 0.5)
        assert C.handover_guard(eta, CORNER, 0.5, "SW2") == C.sw2_guard(eta, WALLS, 0.5)

    def test_guards_zero_exactly_at_the_switch(self):
        assert C.sw1_guard((2.5, 4.9, 0), WALLS, 0.5) == pytest.approx(0.0, abs=1e-15)
        assert C.sw2_guard((2.5, 4.5, 0), WALLS, 0.5) == pytest.approx(0.0, abs=1e-15)
        assert C.arrival_guard((2.5, 4.5, 0), WALLS, 0.5) == pytest.approx(0.0, abs=1e-15)

    @given(st.floats(0, 3), st.floats(0, 5))
    def test_guards_continuous_and_ordered(self, n, e):
        eta = (n, e, 0.0)
        # SW1 (any) switches no later than SW2 (all)
        assert C.sw1_guard(eta, WALLS, 0.5) <= C.sw2_guard(eta, WALLS, 0.5)
        h = C.arrival_guard(eta, WALLS, 0.5)
        assert (h <= 0) == (3 - n <= 0.5 and 5 - e <= 0.5)

    def test_arrival_guard_needs_both_walls(self):
        assert C.arrival_guard((2.6, 3.0, 0), WALLS, 0.5) > 0
        assert C.arrival_guard((2.6, 4.6, 0), WALLS, 0.5) < 0

    def test_bad_criterion_and_walls(self):
        with pytest.raises(ConfigError) as e:
            C.handover_guard((0, 0, 0), WALLS, 0.5, "SW3")
        assert e.value.field == "unberthing.switch"
        with pytest.raises(ConfigError) as e:
            C.prepare_walls([])
        assert e.value.field == "quay.walls"
        with pytest.raises(ConfigError) as e:
            C.prepare_walls([((3, "x"), 0.0)])
        assert e.value.field == "quay.walls[0]"

    def test_wall_objects_accepted(self):
        class W:
            def __init__(self, point, beta):
                self.point, self.beta = point, beta

        assert C.prepare_walls([W((3, 5), 0.0), W((3, 5), math.pi / 2)]) == WALLS


def test_cs3_default_tuning_berths_in_the_window():
    """Our proposal (docs/thesis-notes.md section 7): DP on the default reference from rest at the
    origin, cs3 linear model, saturation + 0.5 s thrust lag: the berthing switch (0.5 m from both walls)
    happens between 80 s and 180 s (we get ~133 s) with little thrust."""
    from docking.reference import DEFAULT_OMEGA_N

    rp = ReferenceParams()
    g = C.dp_gains(M, D)  # defaults omega_n = 0.3, zeta = 1
    Minv = np.linalg.inv(M)
    r = (3.0, 5.0, math.pi / 2)
    util = [0.0]

    def f(t, x):
        eta, nu, tau, ref, z = x[0:3], x[3:6], x[6:9], x[9:18], x[18:21]
        tc = np.array(C.dp_control(g, eta, nu, ref[0:3], ref[3:6], ref[6:9], z))
        util[0] = max(util[0], float(np.max(np.abs(tc) / TAU_MAX)))
        tcs = np.clip(tc, -TAU_MAX, TAU_MAX)
        return np.r_[rot(eta[2]) @ nu, Minv @ (tau - D @ nu), (tcs - tau) / 0.5,
                     reference_rhs(rp, r, ref), C.integrator_derivative(eta, ref[0:3], True)]

    ev = lambda t, x: C.arrival_guard(x[0:3], WALLS, 0.5)
    ev.terminal, ev.direction = True, -1
    sol = solve_ivp(f, (0, 300), np.zeros(21), events=ev, rtol=1e-8, atol=1e-10, max_step=1.0)
    tb = sol.t_events[0][0]
    assert DEFAULT_OMEGA_N == (0.04, 0.04, 0.08)
    assert 120.0 < tb < 145.0
    assert util[0] < 0.1
    x = sol.y[:, -1]
    assert abs(x[2] - math.pi / 2) < 0.02  # heading settled before berthing
    assert np.hypot(x[3], x[4]) < 0.03  # slow approach, m/s
