"""Tests of docking.quay: the three contact models against closed forms, invariance, validation.

Wall time is measured only to fail a run that takes more than 1 s (the issue's bound).
"""

import math
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

import hybrid
from docking import quay as Q
from docking import thrusters as T
from docking import vessel as V
from docking.errors import ConfigError

CS3 = V.preset("cs3")
TH = T.preset("cs3")
BAD = (hybrid.TerminationCause.ZENO, hybrid.TerminationCause.SOLVER_FAILED)


def run(quay, x0_pose_vel, tau, t_end, **kw):
    sysm = Q.open_loop_system(quay, tau)
    x0 = np.r_[x0_pose_vel, quay.initial_state(x0_pose_vel[:3])]
    t0 = time.perf_counter()
    sol = hybrid.solve(sysm, x0, (0.0, t_end), j_max=1000, rtol=1e-9, atol=1e-11, **kw)
    wall = time.perf_counter() - t0
    assert sol.termination not in BAD, sol.message
    assert sol.termination == hybrid.TerminationCause.T_END, sol.message
    assert wall < 1.0, f"run took {wall:.2f} s"
    return sol


def dense_max(sol, fn, n=400):
    """Max of fn(x) over every flow segment, sampled densely."""
    best = -math.inf
    for seg in sol.segments:
        ts = np.linspace(seg.t_start, seg.t_end, n) if seg.t_end > seg.t_start else [seg.t_start]
        for t in ts:
            best = max(best, fn(seg(t)))
    return max(best, max(fn(x) for x in sol.x))


def jumps(sol):
    """(pre, post) state pairs of every jump."""
    idx = np.flatnonzero(np.diff(sol.t) == 0)
    return [(sol.x[i], sol.x[i + 1]) for i in idx]


class TestGeometry:
    def test_thesis_corner(self):
        w1, w2 = Q.thesis_corner()
        assert w1.distance((2.0, 0.0, 0.3)) == pytest.approx(1.0)
        assert w2.distance((0.0, 4.5, 1.0)) == pytest.approx(0.5)
        assert w1.penetration((3.2, 100.0, 0.0)) == pytest.approx(0.2)

    def test_hull_offset(self):
        # bow point 1 m ahead, heading north towards wall N = 3: touches when the reference is at N = 2
        w = Q.Wall((3.0, 0.0), 0.0, offset=(1.0, 0.0))
        assert w.penetration((2.0, 0.0, 0.0)) == pytest.approx(0.0, abs=1e-15)
        assert w.penetration((2.0, 0.0, math.pi / 2)) == pytest.approx(-1.0)

    def test_effective_mass_surge_and_sway(self):
        q = Q.Quay([Q.Wall((3, 0), 0.0)], "rigid", CS3)
        assert q.effective_mass(0.0) == pytest.approx(CS3.M[0, 0])
        Mi = np.linalg.inv(CS3.M)
        assert q.effective_mass(-math.pi / 2) == pytest.approx(1 / Mi[1, 1])


class TestStep:
    def test_push_rests_at_wall_within_kinematic_bound(self):
        q = Q.Quay([Q.Wall((3.0, 5.0), 0.0)], "step", CS3, TH)
        push = 5.0
        sol = run(q, [2.6, 0.0, 0.0, 0.0, 0.0, 0.0], (push, 0.0, 0.0), 150.0)
        assert q.step_force == 100.0
        pre, post = jumps(sol)[0]
        w1 = post[7]
        assert w1 == pytest.approx(pre[3])  # impact speed recorded = surge speed at arrival
        bound = q.step_penetration_bound(0.0, w1, push)
        pmax = dense_max(sol, lambda x: x[0] - 3.0)
        assert 0 < pmax <= bound * (1 + 1e-9)
        assert pmax > 0.8 * bound  # damping takes little; the bound is tight
        xf = sol.x[-1]
        assert xf[6] == 2.0  # sliding
        assert abs(xf[0] - 3.0) < 1e-3 and abs(xf[3]) < 1e-9
        out = q.outputs(xf[:3], xf[3:6], xf[6:], (push, 0, 0))[0]
        assert out.in_contact and out.force == pytest.approx(push, rel=1e-6)

    def test_release_when_push_reverses(self):
        q = Q.Quay([Q.Wall((3.0, 5.0), 0.0)], "step", CS3, TH)
        tau = lambda t, x: (5.0, 0.0, 0.0) if t < 100.0 else (-2.0, 0.0, 0.0)  # noqa: E731
        sol = run(q, [2.9, 0.0, 0.0, 0.0, 0.0, 0.0], tau, 120.0)
        assert sol.x[-1, 6] == 0.0 and sol.x[-1, 0] < 3.0 - 0.05
        i = np.searchsorted(sol.t, 99.9)
        assert sol.x[i, 6] == 2.0

    def test_give_way_above_step_force(self):
        q = Q.Quay([Q.Wall((3.0, 5.0), 0.0)], "step", CS3, step_force=3.0)
        tau = lambda t, x: (2.0, 0.0, 0.0) if t < 40.0 else (4.0, 0.0, 0.0)  # noqa: E731
        sol = run(q, [2.9, 0.0, 0.0, 0.0, 0.0, 0.0], tau, 50.0)
        assert sol.x[-1, 6] == 1.0 and sol.x[-1, 0] > 3.0  # pushed through, as the thesis warns


class TestRigid:
    def test_single_impact_restitution_and_energy(self):
        e = 0.6
        q = Q.Quay([Q.Wall((3.0, 5.0), 0.0)], "rigid", CS3, restitution=e)
        sol = run(q, [2.9, 0.0, 0.0, 0.1, 0.0, 0.0], (0.0, 0.0, 0.0), 20.0)
        js = jumps(sol)
        assert len(js) == 1
        pre, post = js[0]
        assert post[3] == pytest.approx(-e * pre[3], rel=1e-12)
        assert post[8] == pytest.approx(0.5 * CS3.M[0, 0] * (1 - e * e) * pre[3] ** 2, rel=1e-12)
        assert dense_max(sol, lambda x: x[0] - 3.0) < 1e-6

    def test_push_bounces_then_rests(self):
        e = 0.5
        q = Q.Quay([Q.Wall((3.0, 5.0), 0.0)], "rigid", CS3, restitution=e)
        push = 5.0
        sol = run(q, [2.5, 0.0, 0.0, 0.0, 0.0, 0.0], (push, 0.0, 0.0), 60.0)
        js = jumps(sol)
        bounces = [(a, b) for a, b in js if b[6] == 0.0 and b[3] < 0]
        assert len(bounces) >= 2
        for a, b in bounces:
            assert b[3] == pytest.approx(-e * a[3], rel=1e-12)
        assert sol.x[-1, 6] == 1.0 and abs(sol.x[-1, 3]) < 1e-9
        assert dense_max(sol, lambda x: x[0] - 3.0) < 1e-6
        xf = sol.x[-1]
        out = q.outputs(xf[:3], xf[3:6], xf[6:], (push, 0, 0))[0]
        assert out.force == pytest.approx(push, rel=1e-9)

    def test_corner_both_walls_rest(self):
        q = Q.Quay(Q.thesis_corner(), "rigid", CS3, restitution=0.3)
        sol = run(q, [2.7, 4.6, 0.0, 0.0, 0.0, 0.0], (4.0, 4.0, 0.0), 60.0)
        xf = sol.x[-1]
        assert xf[6] == 1.0 and xf[10] == 1.0
        assert abs(xf[0] - 3.0) < 1e-6 and abs(xf[1] - 5.0) < 1e-6

    def test_friction_holds_against_tangential_load(self):
        """Resting on N = 3 under X = 5 N, with Y = 2 N along the wall: mu = 0.5 allows up to 2.5 N of
        friction, so the (regularised) contact only creeps; mu = 0 lets it slide freely."""
        moved, energy = [], []
        for mu in (0.0, 0.5):
            q = Q.Quay([Q.Wall((3.0, 5.0), 0.0)], "rigid", CS3, friction=mu)
            sol = run(q, [3.0 - 1e-5, 0.0, 0.0, 0.0, 0.0, 0.0], (5.0, 2.0, 0.0), 10.0)
            assert sol.x[-1, 6] == 1.0
            moved.append(abs(sol.x[-1, 1]))
            energy.append(sol.x[-1, 8])
        assert moved[0] > 0.3 and moved[1] < 0.03 * moved[0]
        assert energy[1] > energy[0] >= 0.0


class TestFender:
    def test_kelvin_voigt_impact_closed_form(self):
        m, k, c, v0 = 100.0, 2000.0, 150.0, 0.1
        block = V.VesselParams(name="block", mass=m, L_pp=2.0, L_oa=2.0, beam=0.5, draught=0.2, I_z=30.0,
                               M=np.diag([m, 150.0, 40.0]), D=np.zeros((3, 3)))
        q = Q.Quay([Q.Wall((3.0, 0.0), 0.0)], "fender", block, stiffness=k, damping=c)
        sol = run(q, [2.95, 0.0, 0.0, v0, 0.0, 0.0], (0.0, 0.0, 0.0), 12.0)
        wn = math.sqrt(k / m)
        z = c / (2 * math.sqrt(k * m))
        wd = wn * math.sqrt(1 - z * z)
        x = lambda s: v0 / wd * math.exp(-z * wn * s) * math.sin(wd * s)  # noqa: E731
        xd = lambda s: v0 * math.exp(-z * wn * s) * (math.cos(wd * s) - z * wn / wd * math.sin(wd * s))  # noqa: E731
        ts = brentq(lambda s: k * x(s) + c * xd(s), 0.5 * math.pi / wd, math.pi / wd)
        js = jumps(sol)
        assert sol.jump_times[0] == pytest.approx(0.5, abs=1e-9)
        assert sol.jump_times[1] == pytest.approx(0.5 + ts, abs=1e-7)
        pre, post = js[1]
        v_sep = xd(ts)
        assert post[3] == pytest.approx(v_sep, rel=1e-6)
        assert post[9] == pytest.approx(x(ts), rel=1e-6)  # face left at the separation deflection
        e_contact = 0.5 * m * (v0 ** 2 - v_sep ** 2) - 0.5 * k * x(ts) ** 2
        assert post[8] == pytest.approx(e_contact, rel=1e-6)
        # afterwards the face relaxes and its spring energy is dissipated too: energy balance
        assert sol.x[-1, 8] == pytest.approx(0.5 * m * (v0 ** 2 - v_sep ** 2), rel=1e-6)
        assert len(js) == 2

    def test_push_settles_at_static_deflection(self):
        q = Q.Quay([Q.Wall((3.0, 5.0), 0.0)], "fender", CS3)
        assert q.stiffness == pytest.approx(1766, rel=1e-3)
        sol = run(q, [2.6, 0.0, 0.0, 0.0, 0.0, 0.0], (5.0, 0.0, 0.0), 60.0)
        xf = sol.x[-1]
        assert xf[6] == 1.0
        assert xf[0] - 3.0 == pytest.approx(5.0 / q.stiffness, rel=1e-5)

    def test_rated_curve_matches_linear(self):
        k = 1766.0
        ql = Q.Quay([Q.Wall((3.0, 5.0), 0.0)], "fender", CS3, stiffness=k, damping=100.0)
        qc = Q.Quay([Q.Wall((3.0, 5.0), 0.0)], "fender", CS3, curve=([0, 0.01, 0.02], [0, k * 0.01, k * 0.02]),
                    damping=100.0)
        args = ((3.004, 0, 0.1), (0.01, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (1.0, 0, 0))
        assert qc.contact_force(*args) == pytest.approx(ql.contact_force(*args), rel=1e-12)
        assert qc._spring_energy(0.015) == pytest.approx(0.5 * k * 0.015 ** 2)


def _rotate_setup(walls, theta, eta):
    c, s = math.cos(theta), math.sin(theta)
    rw = [Q.Wall((c * w.point[0] - s * w.point[1], s * w.point[0] + c * w.point[1]), w.beta + theta, w.offset)
          for w in walls]
    N, E, psi = eta
    return rw, (c * N - s * E, s * N + c * E, psi + theta)


@settings(max_examples=60, deadline=None)
@given(theta=st.floats(-math.pi, math.pi), model=st.sampled_from(Q.MODELS),
       pose=st.tuples(st.floats(2.5, 3.05), st.floats(4.5, 5.05), st.floats(-math.pi, math.pi)),
       nu=st.tuples(st.floats(-0.2, 0.2), st.floats(-0.2, 0.2), st.floats(-0.1, 0.1)),
       modes=st.tuples(st.integers(0, 2), st.integers(0, 2)),
       tau=st.tuples(st.floats(-10, 10), st.floats(-10, 10), st.floats(-12, 12)))
def test_rotating_the_whole_setup_changes_nothing_in_body_frame(theta, model, pose, nu, modes, tau):
    walls = [Q.Wall((3.0, 5.0), 0.0, (0.3, -0.1)), Q.Wall((3.0, 5.0), math.pi / 2)]
    nmode = {"step": 2, "rigid": 1, "fender": 1}[model]
    z = []
    for mo in modes:
        z += [float(min(mo, nmode)), 0.05, 0.1, 0.002]
    rw, reta = _rotate_setup(walls, theta, pose)
    qa = Q.Quay(walls, model, CS3, TH)
    qb = Q.Quay(rw, model, CS3, TH)
    fa = qa.flow(pose, nu, z, tau)
    fb = qb.flow(reta, nu, z, tau)
    np.testing.assert_allclose(fb[0], fa[0], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(fb[1], fa[1], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(fb[2], fa[2], rtol=1e-9, atol=1e-12)
    for wa, wb in zip(walls, rw):
        assert wb.distance(reta) == pytest.approx(wa.distance(pose), abs=1e-12)
    ga = [g[0] for g in qa.guards(pose, nu, z, tau)]
    gb = [g[0] for g in qb.guards(reta, nu, z, tau)]
    np.testing.assert_allclose(gb, ga, rtol=1e-9, atol=1e-11)
    # the jump takes the most-due transition; two walls due equally (to rounding: a vessel exactly at
    # the corner, both guards equal to 1e-16) may be taken in either order once rotated (hypothesis
    # found theta=2.5 at pose (2.7, 5.0, 0)): compare the jumps where the choice is clear
    due = sorted(ga, reverse=True)
    if len(due) > 1 and due[0] - due[1] <= 1e-12:
        return
    ja, jb = qa.jump(pose, nu, z, tau), qb.jump(reta, nu, z, tau)
    np.testing.assert_allclose(jb[0], ja[0], rtol=1e-9, atol=1e-11)
    np.testing.assert_allclose(jb[1], ja[1], rtol=1e-9, atol=1e-11)


def test_froude_scaled_fender_impact_maps():
    lam = 30.0
    s = math.sqrt(lam)
    psv = V.preset("psv")
    qa = Q.Quay([Q.Wall((3.0, 5.0), 0.0)], "fender", CS3)
    qb = Q.Quay([Q.Wall((3.0 * lam, 5.0 * lam), 0.0)], "fender", psv)
    a = run(qa, [2.9, 0.0, 0.0, 0.05, 0.0, 0.0], (2.0, 0.0, 0.0), 15.0)
    b = run(qb, [2.9 * lam, 0.0, 0.0, 0.05 * s, 0.0, 0.0], (2.0 * lam ** 3, 0.0, 0.0), 15.0 * s)
    np.testing.assert_allclose(b.jump_times, a.jump_times * s, rtol=1e-7)
    for t in (2.0, 5.0, 9.0, 15.0):
        xa, xb = a.interpolate(t), b.interpolate(t * s)
        assert xb[0] == pytest.approx(xa[0] * lam, rel=1e-8)
        assert xb[3] == pytest.approx(xa[3] * s, rel=1e-6, abs=1e-9 * s)
        assert xb[8] == pytest.approx(xa[8] * lam ** 4, rel=1e-6, abs=1e-12 * lam ** 4)


class TestValidation:
    @pytest.mark.parametrize("kwargs,field", [
        (dict(model="glue"), "quay.model"),
        (dict(model="rigid", restitution=1.5), "quay.restitution"),
        (dict(model="rigid", friction=-0.1), "quay.friction"),
        (dict(model="step", thrusters=None), "quay.step_force"),
        (dict(model="step", step_force=-1.0), "quay.step_force"),
        (dict(model="fender", stiffness=0.0), "quay.stiffness"),
        (dict(model="fender", damping=-1.0), "quay.damping"),
        (dict(model="fender", curve=([0, 0.1], [0, -5])), "quay.curve"),
        (dict(vessel="cs3"), "quay.vessel"),
        (dict(walls=[]), "quay.walls"),
        (dict(walls=[(3, 5)]), "quay.walls[0]"),
    ])
    def test_bad_values_name_field(self, kwargs, field):
        args = dict(walls=Q.thesis_corner(), model="step", vessel=CS3, thrusters=TH)
        args.update(kwargs)
        with pytest.raises(ConfigError) as e:
            Q.Quay(**args)
        assert e.value.field == field

    @pytest.mark.parametrize("kwargs,field", [(dict(point=(3, 5), beta=float("nan")), "quay.wall.beta"),
                                              (dict(point=(3,), beta=0.0), "quay.wall.point"),
                                              (dict(point=(3, 5), beta=0.0, offset="bow"), "quay.wall.offset")])
    def test_bad_wall(self, kwargs, field):
        with pytest.raises(ConfigError) as e:
            Q.Wall(**kwargs)
        assert e.value.field == field

    def test_start_past_wall(self):
        q = Q.Quay(Q.thesis_corner(), "rigid", CS3)
        with pytest.raises(ValueError, match="past wall 0"):
            q.initial_state((3.5, 0.0, 0.0))


@settings(max_examples=60, deadline=None)
@given(n=st.floats(-5, 2.9), e=st.floats(-5, 4.9), psi=st.floats(-4, 4), model=st.sampled_from(["step", "rigid"]),
       rel=st.floats(0, 1e-3))
def test_free_fast_path_of_jump_guard_equals_the_full_evaluation(n, e, psi, model, rel):
    from docking.quay import Quay, thesis_corner
    from docking.thrusters import preset as thr
    from docking.vessel import preset as ves
    q = Quay(thesis_corner(), model, ves("cs3"), thr("cs3"))
    z = list(q.initial_state((n, e, psi)))
    z[3] = rel                       # a remembered release point
    eta, nu, tau = (n, e, psi), (0.01, -0.02, 0.001), (0.5, -0.3, 0.1)
    lam = q._evaluate(eta, nu, z, tau)[6]
    full = max(t[0] for t in q._transitions(eta, nu, z, lam))
    assert q.jump_guard(eta, nu, z, tau) == pytest.approx(full, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("model", ["step", "rigid", "fender"])
def test_transitions_of_multiplier_free_modes_do_not_read_the_multiplier(model):
    """A model's ``multiplier_free_modes`` are modes whose transitions give the same values whatever the
    wall's multiplier: what lets the jump guard and the jump map skip the contact evaluation."""
    q = Q.Quay(Q.thesis_corner(), model, CS3, TH)
    assert q.contact.multiplier_free_modes
    z = [0.0, 0.01, 0.0, 0.002] * 2
    for mode in q.contact.multiplier_free_modes:
        for p in (-0.01, 0.0, 0.003):
            outs = []
            for lam_i in (None, 0.7, -2.0):
                out = []
                q.contact.transitions(q, 0, mode, z, p, lam_i, out)
                outs.append(out)
            assert outs[0] and outs[0] == outs[1] == outs[2]


@pytest.mark.parametrize("model", ["step", "rigid", "fender"])
def test_jump_guard_and_jump_skip_the_contact_evaluation_in_multiplier_free_modes(model, monkeypatch):
    """Every wall in a multiplier-free mode: contact_jump_guard and jump evaluate the contact once less
    (the guard not at all) and give bit for bit what the full evaluation gives."""
    q = Q.Quay(Q.thesis_corner(), model, CS3, TH)
    full = Q.Quay(Q.thesis_corner(), model, CS3, TH)
    full._multiplier_free_modes = ()                   # the shortcut off
    calls = {}

    def counted(quay):
        ev = quay._evaluate

        def f(*a):
            calls[quay] = calls.get(quay, 0) + 1
            return ev(*a)
        monkeypatch.setattr(quay, "_evaluate", f)
    counted(q)
    counted(full)
    nu, tau = (0.012, -0.004, 0.002), (0.4, 0.3, 0.05)
    for mode in q.contact.multiplier_free_modes:
        for n in (3.0 - 1e-3, 3.0 + 1e-3):
            eta, z = (n, 4.0, 0.3), [mode, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
            calls.clear()
            assert q.contact_jump_guard(eta, nu, z, tau) == full.contact_jump_guard(eta, nu, z, tau)
            assert calls.get(q, 0) == 0 and calls[full] == 1
            calls.clear()
            (nu_q, z_q), (nu_f, z_f) = q.jump(eta, nu, z, tau), full.jump(eta, nu, z, tau)
            assert nu_q == nu_f and z_q == z_f
            assert calls.get(q, 0) == calls[full] - 1


@pytest.mark.parametrize("model", ["step", "rigid", "fender"])
def test_a_lazy_load_is_asked_for_only_where_a_transition_reads_a_multiplier(model):
    """contact_jump_guard with the load as a function: it is not called with every wall in a
    multiplier-free mode, called once otherwise, and the guard is the one the load itself gives."""
    q = Q.Quay(Q.thesis_corner(), model, CS3, TH)
    nu, tau = (0.012, -0.004, 0.002), (0.4, 0.3, 0.05)
    free = set(q.contact.multiplier_free_modes)
    modes = sorted(free | {1.0, 2.0} if q.contact.constrained_mode is not None else free | {1.0})
    asked = []

    def load():
        asked.append(1)
        return tau
    for m0 in modes:
        for m1 in modes:
            for n in (3.0 - 1e-3, 3.0 + 1e-3):
                eta, z = (n, 4.0, 0.3), [m0, 0.0, 0.0, 0.0, m1, 0.0, 0.0, 0.0]
                asked.clear()
                assert q.contact_jump_guard(eta, nu, z, load) == q.contact_jump_guard(eta, nu, z, tau)
                assert len(asked) == (0 if {m0, m1} <= free else 1), (m0, m1)
    assert any(not ({a, b} <= free) for a in modes for b in modes)    # both branches were taken


def test_impulse_along_given_normals_equals_the_public_impulse_bit_for_bit():
    """Quay._impulse (the normals built once, zero targets not subtracted), as project_into uses it, gives
    what Quay.impulse gives with zero targets."""
    q = Q.Quay(Q.thesis_corner(), "step", CS3, TH)
    eta, nu = (2.9, 4.8, 0.7), (0.02, -0.03, 0.004)
    for walls in ([0], [1], [0, 1], [1, 0]):
        nu_a, lam_a = q.impulse(eta, nu, walls, [0.0] * len(walls))
        nu_b, lam_b = q._impulse(q._normals(eta, walls), nu)
        assert nu_a.tobytes() == nu_b.tobytes() and lam_a.tobytes() == lam_b.tobytes()


def test_step_slow_arrival_slides_without_the_effective_mass(monkeypatch):
    """An arrival slower than slide_speed slides (multiplier in range) without computing the next
    bounce's amplitude, so without the effective mass; a faster one needs it."""
    q = Q.Quay(Q.thesis_corner(), "step", CS3, TH)
    used = []
    em = q.effective_mass
    monkeypatch.setattr(q, "effective_mass", lambda *a: used.append(a) or em(*a))
    eta, tau, z = (3.0, 0.0, 0.0), (1.0, 0.0, 0.0), [0.0] * 8          # pushed north into wall 0
    nu_p, z_p = q.jump(eta, (0.5 * q.slide_speed, 0.0, 0.0), z, tau)
    assert z_p[0] == 2.0 and nu_p[0] == 0.0 and not used
    nu_p, z_p = q.jump(eta, (2.0 * q.slide_speed, 0.0, 0.0), z, tau)
    assert used


def test_a_wall_given_twice_is_refused_and_parallel_or_disjoint_walls_are_not():
    with pytest.raises(ConfigError, match="quay.walls: walls 0 and 1 are one wall"):
        Q.Quay([Q.Wall((3.0, 5.0), 0.0), Q.Wall((3.0, 9.0), 2.0 * math.pi)], "step", CS3, TH)
    with pytest.raises(ConfigError, match="walls 0 and 1 are one wall"):     # overlapping segments
        Q.Quay([Q.Wall((3.0, 5.0), 0.0, extent=(-2, 2)), Q.Wall((3.0, 6.0), 0.0, extent=(0, 3))], "hull", CS3, TH)
    Q.Quay([Q.Wall((3.0, 5.0), 0.0), Q.Wall((8.0, 5.0), 0.0)], "step", CS3, TH)       # parallel lines
    Q.Quay([Q.Wall((3.0, 5.0), 0.0, extent=(-2, 0)), Q.Wall((3.0, 5.0), 0.0, extent=(1, 3))], "hull", CS3, TH)


def test_a_step_wall_that_gives_way_fails_quay_held_and_the_other_models_do_not():
    import docking
    from docking.contact.step import GIVES_WAY
    # F_q = 10 x 1e-3 N: the 2.7 m/s wind pushes the vessel through the wall (24.8 m past it)
    r = docking.run("s2_unb1_reset05", {"thrusters.tau_max": [1e-3, 1e-3, 1e-3]})
    assert r.failed_criterion == "quay_held" and r.metrics["max_penetration"] > GIVES_WAY * 1.971
    assert "F_q = 0.01 N" in r.failure
    # the thesis case is 1e-4 m in: far from it
    r = docking.run("s2_unb1_reset05")
    assert r.success and r.metrics["max_penetration"] < 1e-2 * GIVES_WAY * 1.971
    assert Q.Quay([Q.Wall((3.0, 5.0), 0.0)], "rigid", CS3).contact.gives_way(None) is None
