"""The step model's corner rule (docking/contact/step.py): a vessel pushed into a corner comes to rest
on both walls instead of ending ZENO in alternating plastic impacts.

The runs also run with the rule switched off (``quay.corner_hold = 1``, so no corner qualifies)
and check that the ZENO ending then comes back: they would fail without the rule; the tests of
``Quay.project_into`` on a hand-made corner state check the hold and each condition that lets a
wall go, one at a time. The rigid
model has the same rule (docking/contact/__init__.py ``ImpactContact.rest_in_corner``, which
``Quay.project_into`` asks when its plastic projection would release a held wall).
"""

import math

import numpy as np
import pytest

import docking
import docking.contact.step as step
import hybrid
from docking import closed_loop, scenario
from docking import quay as Q
from docking import thrusters as T
from docking import vessel as V
from tests.docking.envelope_points import point_overrides

CS3 = V.preset("cs3")
TH = T.preset("cs3")
OFF = 1.0          # a quay.corner_hold no corner of two distinct walls reaches (kappa < 1): the plain model


def test_corner_coupling_closed_form():
    q = Q.Quay(Q.thesis_corner(), "step", CS3, TH)
    Mi = np.linalg.inv(CS3.M)
    for psi in (0.3, 0.8, 1.24, 2.0):
        G0 = np.array([math.cos(-psi), math.sin(-psi), 0.0])            # wall N = 3, beta 0
        G1 = np.array([math.cos(math.pi / 2 - psi), math.sin(math.pi / 2 - psi), 0.0])
        kappa = (G0 @ Mi @ G1) ** 2 / ((G0 @ Mi @ G0) * (G1 @ Mi @ G1))
        assert q.corner_coupling(psi, 0, 1) == pytest.approx(kappa, rel=1e-12)
        assert q.corner_coupling(psi, 1, 0) == pytest.approx(kappa, rel=1e-12)
        assert 0.0 <= kappa <= 1.0
    # heading along the walls: the normals are body x and y, kinetically decoupled (M^-1 has no
    # surge-sway term for cs3): an impact on one wall leaves the other's normal speed alone
    assert q.corner_coupling(math.pi / 2, 0, 1) < 1e-12


def _arrival_in_turned_corner(model, w0=2e-3, FN=3.0, FE=3.0, **options):
    """The quay, the pose (at the corner, heading 0.8 rad: kappa = 0.058), the velocity (w_0 = ``w0``
    [m/s] into wall 0, w_1 = 0, no yaw rate), the contact state (wall 1 held) and the body load of a
    NED push (FN, FE) [N], for an arrival at wall 0 whose joint plastic impulse would pull on wall 1."""
    q = Q.Quay(Q.thesis_corner(), model, CS3, TH, **options)
    psi = 0.8
    cp, sp = math.cos(psi), math.sin(psi)
    G = [q.geometry(0.0, 0.0, cp, sp, 0.0, 0.0, 0.0, k)[:2] for k in (0, 1)]
    u, v = np.linalg.solve(np.array(G), [w0, 0.0])
    z = [0.0] * q.n_z
    z[4] = q.contact.constrained_mode
    return q, (3.0, 5.0, psi), (float(u), float(v), 0.0), z, (cp * FN + sp * FE, -sp * FN + cp * FE, 0.0)


def _normal_speeds(q, eta, nu):
    cp, sp = math.cos(eta[2]), math.sin(eta[2])
    return [q.geometry(eta[0], eta[1], cp, sp, nu[0], nu[1], nu[2], k)[4] for k in range(q.n_walls)]


@pytest.mark.parametrize("model", ["step", "rigid"])
def test_project_into_holds_both_walls_by_the_corner_rule(model):
    """Quay.project_into decides the corner rule (ImpactContact.rest_in_corner) with the impulses it
    computes: the joint impulse stands (both walls held, w = 0 on both, both multipliers >= 0);
    with the rule off the same projection releases wall 1, which creeps away."""
    q, eta, nu, z, tau = _arrival_in_turned_corner(model)
    cm = q.contact.constrained_mode
    nu_joint, Lam = q.impulse(eta, nu, [0, 1], [0.0, 0.0])
    assert Lam[1] < 0 and q.corner_coupling(eta[2], 0, 1) >= q.corner_hold
    nu_p, z2, lam_i = q.project_into(eta, nu, z, tau, 0, cm)
    assert np.array_equal(nu_p, nu_joint)
    assert z2[0] == cm and z2[4] == cm
    assert all(abs(w) < 1e-15 for w in _normal_speeds(q, eta, nu_p))
    lam = q._evaluate(eta, tuple(nu_p.tolist()), z2, tau)[6]
    assert lam_i == lam[0] and 0.0 <= lam[0] <= q.contact.hold_limit(q) and 0.0 <= lam[1]
    assert q.kinetic_energy(nu_p) < q.kinetic_energy(nu)

    q, eta, nu, z, tau = _arrival_in_turned_corner(model, corner_hold=OFF)
    nu_p, z2, lam_i = q.project_into(eta, nu, z, tau, 0, cm)
    assert np.array_equal(nu_p, q.impulse(eta, nu, [0], [0.0])[0])
    assert z2[0] == cm and z2[4] == 0.0
    w0, w1 = _normal_speeds(q, eta, nu_p)
    assert abs(w0) < 1e-15 and -q.contact.tiny(q) < w1 < 0.0


def test_project_into_on_a_model_without_a_corner_rule_gives_the_plain_projection():
    """A contact model that is not an ImpactContact (docking.contact.ContactModel's default
    rest_in_corner: none) may use Quay.project_into: the wall that would pull is released."""
    from docking.contact import ContactModel
    q, eta, nu, z, tau = _arrival_in_turned_corner("step")
    cm = q.contact.constrained_mode

    class Plain(ContactModel):
        name = "plain"
        constrained_mode = cm
    q.contact = Plain()
    nu_p, z2, _ = q.project_into(eta, nu, z, tau, 0, cm)
    assert np.array_equal(nu_p, q.impulse(eta, nu, [0], [0.0])[0])
    assert z2[0] == cm and z2[4] == 0.0


@pytest.mark.parametrize("model, case", [("step", "fast"), ("rigid", "fast"), ("step", "pulled"),
                                         ("rigid", "pulled"), ("step", "gives_way")])
def test_project_into_releases_where_the_corner_rule_does_not_hold(model, case):
    """Each other condition of the rule, failed alone: the released wall would leave faster than
    tiny(quay) (w_0 = 2 cm/s), the load pulls it off the wall once held (a push out of wall 1), or
    its multiplier would exceed hold_limit (step: F_q = 1 N against the 3 N push)."""
    options = {"fast": dict(w0=2e-2), "pulled": dict(FE=-3.0), "gives_way": dict(step_force=1.0)}[case]
    q, eta, nu, z, tau = _arrival_in_turned_corner(model, **options)
    cm = q.contact.constrained_mode
    assert q.impulse(eta, nu, [0, 1], [0.0, 0.0])[1][1] < 0
    nu_p, z2, lam_i = q.project_into(eta, nu, z, tau, 0, cm)
    assert np.array_equal(nu_p, q.impulse(eta, nu, [0], [0.0])[0])
    assert z2[0] == cm and z2[4] == 0.0
    w1 = _normal_speeds(q, eta, nu_p)[1]
    assert (w1 < -q.contact.tiny(q)) == (case == "fast")


def _push_into_corner(psi0, FN=3.0, FE=3.0, t_end=60.0, model="step", hold=None):
    """The vessel at rest 0.2 m off both walls, heading psi0, under a constant NED load (FN, FE) [N]
    into the corner (``hold``: ``quay.corner_hold``, None for the default)."""
    q = Q.Quay(Q.thesis_corner(), model, CS3, TH, **({} if hold is None else {"corner_hold": hold}))

    def tau(t, x):
        c, s = math.cos(x[2]), math.sin(x[2])
        return (c * FN + s * FE, -s * FN + c * FE, 0.0)

    x0 = np.r_[[2.8, 4.8, psi0, 0.0, 0.0, 0.0], q.initial_state([2.8, 4.8, psi0])]
    sol = hybrid.solve(Q.open_loop_system(q, tau), x0, (0.0, t_end), j_max=2000, rtol=1e-9, atol=1e-11)
    return q, sol


def test_corner_hold_is_a_scenario_key_with_its_default_and_range():
    from docking.contact import CORNER_COUPLING
    from docking.errors import ConfigError
    assert step.CORNER_COUPLING == CORNER_COUPLING == 1e-3
    for model in ("step", "rigid"):
        loop = closed_loop.build(scenario.load("s2_unb1_reset05", {"quay.model": model}))
        assert loop.plant.quay.corner_hold == CORNER_COUPLING
        loop = closed_loop.build(scenario.load("s2_unb1_reset05", {"quay.model": model, "quay.corner_hold": 0.5}))
        assert loop.plant.quay.corner_hold == 0.5
    with pytest.raises(ConfigError, match="quay.corner_hold"):
        scenario.load("s2_unb1_reset05", {"quay.corner_hold": 1.5})


@pytest.mark.parametrize("psi0", [0.8, 1.0])
def test_rigid_model_pushed_into_a_turned_corner_rests_on_both_walls(psi0):
    """The rigid model (restitution 0.5) had the same ZENO in the corner; the shared rule holds it."""
    q, sol = _push_into_corner(psi0, model="rigid")
    assert q.corner_coupling(psi0, 0, 1) > q.corner_hold
    assert sol.termination == hybrid.TerminationCause.T_END, sol.message
    xf = sol.x[-1]
    assert xf[6] == 1.0 and xf[10] == 1.0                           # resting contact on both walls
    assert abs(xf[0] - 3.0) < 1e-6 and abs(xf[1] - 5.0) < 1e-6
    assert np.hypot(xf[3], xf[4]) < 1e-6
    assert np.all(sol.x[:, 8] >= -1e-15) and np.all(sol.x[:, 12] >= -1e-15)   # dissipated, never gained
    _, plain = _push_into_corner(psi0, model="rigid", hold=OFF)
    assert plain.termination == hybrid.TerminationCause.ZENO


@pytest.mark.parametrize("psi0", [0.8, 1.0])
def test_vessel_pushed_into_a_turned_corner_rests_on_both_walls(psi0):
    q, sol = _push_into_corner(psi0)
    assert q.corner_coupling(psi0, 0, 1) > q.corner_hold    # the rule's regime
    assert sol.termination == hybrid.TerminationCause.T_END, sol.message
    xf = sol.x[-1]
    assert xf[6] == 2.0 and xf[10] == 2.0                           # resting (sliding mode) on both
    assert abs(xf[0] - 3.0) < 1e-6 and abs(xf[1] - 5.0) < 1e-6
    assert np.hypot(xf[3], xf[4]) < 1e-6
    # penetration bounded by the kinematics of the fastest impact (push <= |F| = 4.24 N on either wall)
    w_max = max(abs(x[k]) for x in sol.x for k in (7, 11))
    bound = max(q.step_penetration_bound(psi, w_max, math.hypot(3.0, 3.0), wall)
                for psi in np.linspace(sol.x[:, 2].min(), sol.x[:, 2].max(), 5) for wall in (0, 1))
    assert 0.0 < sol.x[:, 0].max() - 3.0 <= bound and 0.0 < sol.x[:, 1].max() - 5.0 <= bound
    # the held walls' multipliers carry the load: the NED push into the corner, both positive
    out = q.outputs(xf[:3], xf[3:6], xf[6:], (math.cos(xf[2]) * 3 + math.sin(xf[2]) * 3,
                                               -math.sin(xf[2]) * 3 + math.cos(xf[2]) * 3, 0.0))
    assert out[0].force > 0 and out[1].force > 0
    assert np.all(sol.x[:, 8] >= -1e-15) and np.all(sol.x[:, 12] >= -1e-15)   # dissipated, never gained
    # without the rule, the same corner rattles into ZENO with one wall held, the other bouncing
    _, plain = _push_into_corner(psi0, hold=OFF)
    assert plain.termination == hybrid.TerminationCause.ZENO
    assert sorted(plain.x[-1, [6, 10]].tolist()) == [0.0, 2.0]


def test_weakly_coupled_corner_is_left_to_the_plain_model():
    """Heading 3 deg off the thesis berth's 90 deg: kappa = 6e-4 < CORNER_COUPLING, the rule does not
    fire; the run is the plain model's jump for jump, whose own (fast-dying) exchange of impacts ends
    resting on both walls."""
    psi0 = math.pi / 2 - 0.05
    q, sol = _push_into_corner(psi0, t_end=100.0)
    assert 1e-4 < q.corner_coupling(psi0, 0, 1) < q.corner_hold
    assert sol.termination == hybrid.TerminationCause.T_END, sol.message
    assert sol.x[-1, 6] == 2.0 and sol.x[-1, 10] == 2.0
    _, plain = _push_into_corner(psi0, t_end=100.0, hold=OFF)
    assert np.array_equal(sol.jump_times, plain.jump_times)
    assert np.array_equal(sol.x[-1], plain.x[-1])


def _onshore_130(hold=None):
    base = "s2_unb1_reset05"
    ov = point_overrides(base, "UNB1:0.5", {"wind.speed": 5.625, "wind.direction_from": 130.0})
    if hold is not None:
        ov["quay.corner_hold"] = hold
    return docking.run(base, ov)


def test_onshore_wind_130_deg_held_in_the_corner_then_departs():
    """The envelope point (UNB1:0.5, wind 5.625 m/s from 130 deg, onset 180 s) that ended ZENO at
    206.43 s: now the vessel comes to rest on both walls at ~206.4 s, is held there until the
    unberthing starts (233.07 s) and departs, clear at ~251.5 s."""
    r = _onshore_130()
    sol = r.solution
    assert sol.termination == hybrid.TerminationCause.T_END, sol.message
    assert r.success, r.failure
    m = r.metrics
    assert 230.0 < m["unberthing_start"] < m["clear_time"] < 260.0
    assert m["max_penetration"] < 1e-3
    names = sol.state_names
    i0, i1 = names.index("plant.wall0.mode"), names.index("plant.wall1.mode")
    held = (sol.t > 207.0) & (sol.t < m["unberthing_start"] - 1.0)
    assert held.any()
    assert np.all(sol.x[held, i0] == 2.0) and np.all(sol.x[held, i1] == 2.0)   # resting on both walls
    # and without the rule: the ZENO of the diagnosis (one wall held, the other bouncing)
    plain = _onshore_130(hold=OFF).solution
    assert plain.termination == hybrid.TerminationCause.ZENO
    assert 206.0 < plain.zeno_time < 207.0
    assert sorted(plain.x[-1, [i0, i1]].tolist()) == [0.0, 2.0]
