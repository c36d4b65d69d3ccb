"""Hull contact (docking/contact/hull.py) against closed forms; weather at the quay (docking/wind.py)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.optimize import brentq

import hybrid
import docking
from docking import quay as Q
from docking.contact.hull import hull_contact_points
from docking.errors import ConfigError
from docking.registry import VESSELS
from docking.vessel import VesselParams, outline
from docking.wind import SHELTER_MIN, quay_current, shelter_factor

CS3 = VESSELS.get("cs3").vessel()
TH = VESSELS.get("cs3").thruster_params(CS3)
M1, M2, IZ = 100.0, 160.0, 40.0
# a vessel without damping and with a diagonal mass matrix: the closed forms are exact
BOX = VesselParams(name="box", mass=80.0, L_pp=2.0, L_oa=2.2, beam=0.44, draught=0.15, I_z=20.0,
                   M=np.diag([M1, M2, IZ]), D=np.zeros((3, 3)))
B2 = BOX.beam / 2


def _run(quay, x0, t_end, load=(0.0, 0.0, 0.0), max_step=0.002):
    sysm = Q.open_loop_system(quay, load)
    return hybrid.solve(sysm, np.asarray(x0, float), (0.0, t_end), 200, rtol=1e-10, atol=1e-12,
                        max_step=max_step)


def _beam_on(v0, gap=0.01):
    """Heading east alongside the wall N = 3 (quay to the north), drifting north at v0."""
    return [3.0 - B2 - gap, 5.0, math.pi / 2, 0.0, -v0, 0.0] + [0.0] * 4


def test_fender_impact_matches_the_spring_damper_closed_form():
    k, c, v0 = 2000.0, 150.0, 0.05
    q = Q.Quay([Q.Wall((3.0, 5.0), 0.0, extent=(-20, 20))], "hull", BOX, TH, stiffness=k, damping=c,
               fenders=[0.0])
    sol = _run(q, _beam_on(v0), 3.0)
    x = np.asarray(sol.x)
    comp = x[:, 0] + B2 - 3.0
    wn = math.sqrt(k / M2)
    zeta = c / (2 * math.sqrt(k * M2))
    wd = wn * math.sqrt(1 - zeta ** 2)
    pos = lambda t: v0 / wd * math.exp(-zeta * wn * t) * math.sin(wd * t)  # noqa: E731
    vel = lambda t: v0 * math.exp(-zeta * wn * t) * (math.cos(wd * t) - zeta * wn / wd * math.sin(wd * t))  # noqa: E731
    t_max = math.atan2(wd, zeta * wn) / wd
    t_sep = brentq(lambda t: k * pos(t) + c * vel(t), t_max, math.pi / wd)
    assert comp.max() == pytest.approx(pos(t_max), rel=1e-3)
    v_out = x[-1, 4]                     # body sway; heading east: +v is south, away from the quay
    assert v_out == pytest.approx(-vel(t_sep), rel=1e-3)
    # energy: what the vessel lost is what the contact dissipated (wall0.energy)
    lost = 0.5 * M2 * (v0 ** 2 - v_out ** 2)
    assert x[-1, 8] == pytest.approx(lost, rel=1e-3)
    assert abs(x[-1, 5]) < 1e-9          # a fender at the reference point: no yaw


def test_undamped_fender_returns_the_impact_speed():
    q = Q.Quay([Q.Wall((3.0, 5.0), 0.0)], "hull", BOX, TH, stiffness=2000.0, damping=0.0, fenders=[0.0])
    x = np.asarray(_run(q, _beam_on(0.04), 3.0).x)
    assert x[-1, 4] == pytest.approx(0.04, rel=1e-6)
    assert (x[:, 0] + B2 - 3.0).max() == pytest.approx(0.04 * math.sqrt(M2 / 2000.0), rel=1e-4)


def test_off_centre_contact_gives_the_yaw_rate_of_r_cross_f():
    xf = 0.4                # fender 0.4 m ahead of the reference point (along +E), on the flat side
    q = Q.Quay([Q.Wall((3.0, 5.0), 0.0)], "hull", BOX, TH, stiffness=3000.0, damping=100.0, fenders=[xf])
    # the first contact only (touch, leave): after it the turning vessel's stern swings into the quay
    sysm = Q.open_loop_system(q)
    sol = hybrid.solve(sysm, np.asarray(_beam_on(0.03)), (0.0, 2.5), 2, rtol=1e-10, atol=1e-12, max_step=0.002)
    x = np.asarray(sol.x)
    assert x[-1, 6] == 0.0 and x[:, 6].max() == 1.0      # it touched and has left
    dv, dr = x[-1, 4] - x[0, 4], x[-1, 5] - x[0, 5]
    # impulse P along the wall normal at body x = xf: dv = P / m22, dr = xf P / Iz
    assert dr > 0.0
    assert dr / dv == pytest.approx(xf * M2 / IZ, rel=0.02)
    # and at an instant: the yaw moment is r x F of the contact points
    eta = (3.0 - B2 + 0.004, 5.0, math.pi / 2 + 0.01)
    nu = (0.0, -0.01, 0.0)
    z = [1.0, 0.0, 0.0, 0.0]
    X, Y, Nm = q.contact_force(eta, nu, z, (0.0, 0.0, 0.0))
    mz = sum((p["point"][0] - eta[0]) * p["force"][1] - (p["point"][1] - eta[1]) * p["force"][0]
             for p in hull_contact_points(q, eta, nu))
    assert Nm == pytest.approx(mz, rel=1e-9)
    assert Nm > 0


@pytest.mark.parametrize("ratio, sticks", [(0.9, True), (1.15, False)])
def test_stiction_holds_below_mu_s_n_and_slides_with_mu_k_n_above(ratio, sticks):
    mu, mus, P = 0.3, 0.4, 5.0
    q = Q.Quay([Q.Wall((3.0, 5.0), 0.0)], "hull", BOX, TH, stiffness=3000.0, damping=300.0, friction=mu,
               friction_static=mus, fender_spacing=0.1)
    F = ratio * mus * P
    # heading east: surge pushes along the quay, sway -Y (port) presses the vessel onto it
    # the vessel settles on the fenders under P for 2 s, then F pushes it along
    sysm = Q.open_loop_system(q, lambda t, x: (F if t > 2.0 else 0.0, -P, 0.0))
    x0 = np.array(_beam_on(0.0, gap=0.0005))
    sol = hybrid.solve(sysm, x0, (0.0, 12.0), 200, rtol=1e-9, atol=1e-12, max_step=0.05)
    t = np.asarray(sol.t)
    X = np.asarray(sol.x)
    e = X[:, 1]
    if sticks:
        assert abs(e[-1] - e[t <= 2.0][-1]) < 1e-4
    else:
        a_pred = (F - mu * P) / M1
        k1, k2 = np.searchsorted(t, 6.0), len(t) - 1
        a = (X[k2, 3] - X[k1, 3]) / (t[k2] - t[k1])
        assert a == pytest.approx(a_pred, rel=0.03)


def test_a_point_beyond_the_quay_end_is_not_in_contact_and_two_quays_coexist():
    # quay A: wall N = 3 for E in [0, 4]; quay B: wall N = 3 for E in [10, 14] (s = E - 5)
    walls = [Q.Wall((3.0, 5.0), 0.0, extent=(-5.0, -1.0)), Q.Wall((3.0, 5.0), 0.0, extent=(5.0, 9.0))]
    q = Q.Quay(walls, "hull", CS3, TH, fenders=None)
    for E, touching in ((2.0, [True, False]), (12.0, [False, True]), (7.0, [False, False])):
        eta = (3.0 - CS3.beam / 2 + 0.003, E, math.pi / 2)
        m = [q.contact.measure(q, i, eta[0], eta[1], 0.0, 1.0) > 0 for i in range(2)]
        assert m == touching, (E, m)
    eta = (3.0 - CS3.beam / 2 + 0.003, 7.0, math.pi / 2)
    assert q.jump_guard(eta, (0, 0, 0), [0.0] * 8, (0, 0, 0)) < 0


def test_bad_hull_options_are_refused_by_name():
    with pytest.raises(ConfigError, match="quay.friction_static"):
        Q.Quay([Q.Wall((3.0, 5.0), 0.0)], "hull", CS3, TH, friction=0.4, friction_static=0.2)
    with pytest.raises(ConfigError, match="quay.fenders"):
        Q.Quay([Q.Wall((3.0, 5.0), 0.0, extent=(-1, 1))], "hull", CS3, TH, fenders=[5.0])
    with pytest.raises(ConfigError, match="extent"):
        Q.Wall((3.0, 5.0), 0.0, extent=(1.0, -1.0))
    # a pitch giving more than 64 fenders along the hull (1e-9 m: 2e9 fenders per contact
    # evaluation, out of memory) is refused; 64 exactly is not
    from docking.contact.hull import MAX_FENDERS_ALONG_HULL
    with pytest.raises(ConfigError, match="quay.fender_spacing: must be >= 0.0355"):
        Q.Quay([Q.Wall((3.0, 5.0), 0.0)], "hull", CS3, TH, fender_spacing=1e-9)
    Q.Quay([Q.Wall((3.0, 5.0), 0.0)], "hull", CS3, TH, fender_spacing=CS3.L_oa / MAX_FENDERS_ALONG_HULL)


def _rot(theta, n, e):
    c, s = math.cos(theta), math.sin(theta)
    return c * n - s * e, s * n + c * e


@settings(max_examples=40, deadline=None)
@given(theta=st.floats(-math.pi, math.pi),
       pose=st.tuples(st.floats(2.6, 2.85), st.floats(3.0, 7.0), st.floats(1.3, 1.85)),
       nu=st.tuples(st.floats(-0.05, 0.05), st.floats(-0.05, 0.05), st.floats(-0.05, 0.05)),
       modes=st.tuples(st.integers(0, 1), st.integers(0, 1)),
       tau=st.tuples(st.floats(-10, 10), st.floats(-10, 10), st.floats(-12, 12)))
def test_rotating_quay_vessel_and_load_together_changes_no_hull_contact(theta, pose, nu, modes, tau):
    walls = [Q.Wall((3.0, 5.0), 0.0, extent=(-4.0, 0.0)), Q.Wall((3.0, 5.0), math.pi / 2, extent=(0.0, 4.0))]
    rw = [Q.Wall(_rot(theta, *w.point), w.beta + theta, extent=w.extent) for w in walls]
    reta = _rot(theta, pose[0], pose[1]) + (pose[2] + theta,)
    z = []
    for mo in modes:
        z += [float(mo), 0.0, 0.0, 0.0]
    kw = dict(friction=0.3, friction_static=0.4)
    qa, qb = Q.Quay(walls, "hull", CS3, TH, **kw), Q.Quay(rw, "hull", CS3, TH, **kw)
    fa, fb = qa.flow(pose, nu, z, tau), qb.flow(reta, nu, z, tau)   # body-frame load: the same
    for a, b in zip(fa, fb):
        np.testing.assert_allclose(b, a, rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose([g[0] for g in qb.guards(reta, nu, z, tau)],
                               [g[0] for g in qa.guards(pose, nu, z, tau)], rtol=1e-8, atol=1e-11)
    oa, ob = qa.outputs(pose, nu, z, tau), qb.outputs(reta, nu, z, tau)
    for a, b in zip(oa, ob):
        assert b.penetration == pytest.approx(a.penetration, abs=1e-10)
        assert b.force == pytest.approx(a.force, rel=1e-8, abs=1e-9)


def _hull_crossing(quay, eta):
    """Deepest point of the drawn hull past each wall line, within the wall (independent geometry)."""
    pts = outline(quay.vessel)[:-1]
    c, s = math.cos(eta[2]), math.sin(eta[2])
    out = []
    for w in quay.walls:
        P = [(eta[0] + x * c - y * s, eta[1] + x * s + y * c) for x, y in pts]
        ps = [w.penetration((n, e, 0.0)) for n, e in P if w.extent[0] <= w.along(n, e) <= w.extent[1]]
        out.append(max(ps) if ps else -math.inf)
    return out


def test_a_hull_contact_berthing_keeps_the_drawn_hull_within_the_reported_penetration():
    over = {"quay.model": "hull", "quay.beta": [0.0], "quay.length": 8.0, "quay.friction": 0.3,
            "quay.friction_static": 0.4, "mission.berth": [2.78, 5.0, 90.0], "sim.t_end": 200.0}
    r = docking.run("s1_unb1_noreset", over)
    q = docking.make_plant("s1_unb1_noreset", quay={"model": "hull", "beta": [0.0], "length": 8.0}).model.quay
    S = r.signals
    eta = np.column_stack([S["N"], S["E"], S["psi"]])
    cross = np.array([_hull_crossing(q, e)[0] for e in eta])
    pen = S["penetration"][:, 0]
    on = np.isfinite(cross)              # part of the hull alongside the quay
    assert on.any() and (pen[~on] < 0).all()
    np.testing.assert_allclose(pen[on], cross[on], atol=1e-12)
    assert r.metrics["first_contact_time"] is not None and 0 < cross.max() < q.fender_projection
    assert r.metrics["max_penetration"] == pytest.approx(cross.max(), rel=1e-9)
    from docking import plots
    fig = plots.plot_hull_contact(r)
    assert len(fig.axes) == 3
    with pytest.raises(ValueError, match="hull"):
        plots.plot_hull_contact(docking.run("s1_unb1_noreset", {"sim.t_end": 1.0}))


# -- weather at the quay -------------------------------------------------------------------------------
WALL = Q.Wall((3.0, 5.0), 0.0, extent=(-10.0, 10.0))     # quay to the north of N = 3


def test_shelter_only_for_wind_off_the_quay_and_decaying_downstream():
    H = 0.2
    from_quay = 0.0 - math.pi       # wind from the north blows south, to beta_w = pi
    f_near = shelter_factor(2.9, 5.0, from_quay, [WALL], H)
    f_far = shelter_factor(3.0 - 40 * H, 5.0, from_quay, [WALL], H)
    assert f_near == pytest.approx(SHELTER_MIN)
    assert f_far == pytest.approx(1 - 5.0 * H / (40 * H))
    assert shelter_factor(2.9, 5.0, 0.0, [WALL], H) == 1.0            # wind from the sea
    assert shelter_factor(2.9, 30.0, from_quay, [WALL], H) == 1.0      # beyond the quay's end
    # oblique: the fetch over water is d / cos(theta)
    th = math.radians(60)
    assert shelter_factor(3.0 - 10 * H, 5.0, math.pi - th, [WALL], H) == pytest.approx(
        1 - 5.0 * H / (10 * H / math.cos(th)))
    assert shelter_factor(2.9, 5.0, from_quay, [WALL], 0.0) == 1.0


def test_sheltered_wind_reaches_the_plant_signals():
    kw = dict(wind={"speed": 2.0, "direction_from": 0.0, "onset": 0.0})
    p0 = docking.make_plant(wind=kw["wind"])
    p1 = docking.make_plant(wind={**kw["wind"], "shelter_height": 0.1})
    x = list(p0.x0)
    x[0], x[1], x[2] = 2.6, 4.0, math.pi / 2
    y0, y1 = p0.model.output(x), p1.model.output(x)
    V, b, f = p1.model.wind_at(x)
    assert f == pytest.approx(shelter_factor(2.6, 4.0, b, p1.model.walls, 0.1)) and f < 1
    Yw = p0.model.output(x)[8]
    assert y1[8] == pytest.approx(Yw * f * f, rel=1e-9)      # load ~ V^2 (vessel at rest)
    assert y0[8] == pytest.approx(Yw)


def test_current_turns_along_the_quay():
    cur = (0.2, 0.1)                          # towards the quay (north) and along it (east)
    vN, vE = quay_current(3.0, 5.0, cur, [WALL], 0.5)
    assert (vN, vE) == pytest.approx((0.0, 0.1), abs=1e-12)        # at the wall: along it only
    vN, vE = quay_current(3.0 - 0.5, 5.0, cur, [WALL], 0.5)
    assert vN == pytest.approx(0.2 * (1 - math.exp(-1.0))) and vE == pytest.approx(0.1)
    assert quay_current(3.0 - 0.5, 5.0, cur, [WALL], None) == cur
    p = docking.make_plant(quay={"beta": [0.0]}, current={"speed": 0.2, "direction_to": 0.0, "wall_decay": 0.5})
    x = list(p.x0)
    x[0] = 2.5
    out = dict(zip(p.output_names, p.model.output(x)))
    assert out["Vc_N"] == pytest.approx(0.2 * (1 - math.exp(-1.0))) and out["Vc_E"] == pytest.approx(0.0, abs=1e-15)


def test_the_thesis_corner_berths_with_hull_contact_and_the_metrics_read_the_hull():
    # the berthing switch measured from the reference point, which the hull keeps L_oa/2 off the
    # wall ahead in a corner: the run stayed in DP and failed 'berthed' with distances near 0
    r = docking.run("s1_unb1_reset05", {"quay.model": "hull", "sim.t_end": 200.0})
    m = r.metrics
    assert m["berthing_time"] is not None and m["berthing_time"] < m["first_contact_time"] < 120.0
    # max_bounce read the reference point's distance at the hull's sample: about half a beam
    assert m["max_bounce"] < 0.2 and m["impact_speed"] is not None
    # a run that cannot berth says which distances the switch reads
    r = docking.run("s1_unb1_reset05", {"quay.model": "hull", "sim.t_end": 60.0})
    assert r.failed_criterion == "berthed" and "the hull's distances at the end" in r.failure
