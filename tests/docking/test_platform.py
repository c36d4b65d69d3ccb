"""The platform of issue 9: outside controllers and vessel presets through run, campaign and envelope.

The controller and the vessel preset live in tests/docking/own_controller.py, written with the
documented public names only; the shipped example docking/examples/push_off.py likewise.
"""

import math

import numpy as np
import pytest

import docking
import hybrid
from docking import registry
from docking.campaign import load_results, run_tasks
from docking.envelope import envelope
from docking.errors import ConfigError
from hybrid.composite import HybridSubsystem, connect
from tests.docking.own_controller import BIG_CS3, TRANSIT

REF = "tests.docking.own_controller:TRANSIT"
PUSH_OFF = "docking.examples.push_off:PUSH_OFF"


@pytest.fixture
def registered():
    docking.register_controller("transit_test", TRANSIT, replace=True)
    docking.register_vessel(BIG_CS3, replace=True)
    yield
    registry.CONTROLLERS.unregister("transit_test")
    registry.VESSELS.unregister("big_cs3")


# -- docking.run ---------------------------------------------------------------------------------
@pytest.mark.parametrize("how", ["object", "name", "reference", "override"])
def test_outside_controller_runs_and_reaches_its_set_point(registered, how):
    kw = {"object": dict(controller=TRANSIT), "name": dict(controller="transit_test"),
          "reference": dict(controller=REF), "override": dict(overrides={"control.controller": REF})}[how]
    ov = {"sim.t_end": 150.0, **kw.pop("overrides", {})}
    res = docking.run("s1_unb1_reset05", overrides=ov, **kw)
    assert str(res.solution.termination) == "T_END"
    # the mode names, not numbers, in RunResult.modes (with "sup" kept for the JSON contract)
    assert [m["name"] for m in res.modes] == ["transit", "station keeping"]
    assert [m["sup"] for m in res.modes] == [1, 2]
    # the transit ends within ARRIVED of the waypoint (1, 1): the mode switch happened there
    k = int(np.searchsorted(res.signals["t"], res.modes[1]["t"]))
    assert math.hypot(res.signals["N"][k] - 1.0, res.signals["E"][k] - 1.0) == pytest.approx(0.1, abs=1e-3)
    # then it holds the final set-point (0, 0, 180 deg)
    assert res.metrics["final_pose_error"] < 0.01 and res.metrics["final_heading_error"] < 0.01
    # no docking phases declared: the criteria that need them are skipped, with a reason
    assert set(res.skipped_criteria) == {"berthed", "departed", "clear_within", "no_recontact"}
    assert "declares no 'berthed' phase" in res.skipped_criteria["berthed"]
    assert res.success and res.metrics["berthing_time"] is None
    assert res.to_json()["skipped_criteria"] == res.skipped_criteria
    assert np.isnan(res.signals["N_d"]).all()            # no reference declared


def test_thesis_controller_is_the_registered_default_with_mode_names():
    assert "thesis" in registry.CONTROLLERS.names()
    res = docking.run("s1_unb2_reset05", overrides={"sim.t_end": 300.0})
    assert res.config["control"]["controller"] == "thesis"
    assert [m["name"] for m in res.modes] == ["DP", "berthing", "UNB2", "DP after hand-over"]
    assert res.metrics["handover_time"] == res.modes[3]["t"]
    assert res.skipped_criteria == {}


def test_shipped_example_controller_docks_and_is_judged_like_the_thesis():
    res = docking.run("s1_unb1_reset05", controller=PUSH_OFF)
    assert res.success, res.failure
    assert [m["name"] for m in res.modes] == ["approach", "at quay", "push off", "station keeping"]
    m = res.metrics
    # the phases map onto the thesis's metrics: berthed = "at quay", departed = "push off"
    assert m["berthing_time"] == res.modes[1]["t"] and m["unberthing_start"] == res.modes[2]["t"]
    # departure quay_time (100 s) after arrival, and clear of both walls by 0.5 m at the hand-over
    assert m["unberthing_start"] - m["berthing_time"] == pytest.approx(100.0, abs=1e-6)
    assert m["clear_time"] == pytest.approx(m["handover_time"], abs=0.05)


def test_bad_controllers_fail_with_a_message_naming_what_to_do():
    with pytest.raises(ConfigError, match=r"control.controller: must be a registered controller \(thesis, ferry\) or a .*module:attribute"):
        docking.run("s1_unb1_reset05", controller="nope")
    with pytest.raises(ConfigError, match="cannot import module 'no_such_mod'"):
        docking.run("s1_unb1_reset05", controller="no_such_mod:X")

    def wrong_input(config, plant):
        return HybridSubsystem(None, None, output=lambda x, u: [0.0, 0.0, 0.0], state_dim=0, input_dim=1,
                               output_dim=3, input_names=("speed",), name="c", feedthrough=True)
    with pytest.raises(ValueError, match="input 'speed' is not a plant signal; plant signals are N, E"):
        docking.run("s1_unb1_reset05", controller=wrong_input)

    def two_outputs(config, plant):
        return HybridSubsystem(None, None, output=lambda x, u: [0.0, 0.0], state_dim=0, input_dim=1,
                               output_dim=2, input_names=("N",), name="c", feedthrough=True)
    with pytest.raises(ValueError, match="commanded force"):
        docking.run("s1_unb1_reset05", controller=two_outputs)
    with pytest.raises(ValueError, match="phases name modes"):
        docking.Controller(wrong_input, modes=("a",), phases={"berthed": "b"})
    # a reference to something that is no factory is refused naming the key, before it is called
    for ref, why in [("builtins:len", r"does not take \(config, plant\): len\(obj, /\)"),
                     ("os:system", "does not take"), ("builtins:dict", "the class dict, not a HybridSubsystem"),
                     ("docking.api:__doc__", "a str, not callable")]:
        with pytest.raises(ConfigError, match=f"control.controller: '{ref}' is .*{why}"):
            docking.run("s1_unb1_reset05", controller=ref)
    with pytest.raises(ConfigError, match="control.controller: .*must return a hybrid.composite.HybridSubsystem"):
        docking.run("s1_unb1_reset05", controller=lambda config, plant: None)


# -- make_plant ----------------------------------------------------------------------------------
def test_make_plant_composes_with_a_plain_connect():
    from scipy.integrate import solve_ivp
    plant = docking.make_plant(vessel="cs3", wind={"speed": 0.0})
    assert plant.output_names == docking.PLANT_OUTPUT.names and plant.units["Nw"] == "N m"
    k = 2.0       # N/m: a spring pulling the vessel to N = 0 in surge (below the 10 N thrust limit)
    pull = HybridSubsystem(None, None, output=lambda x, u: np.array([-k * u[0], 0.0, 0.0]), state_dim=0,
                           input_dim=1, output_dim=3, input_names=("N",), name="pull", feedthrough=True)
    loop = connect([plant, pull], {"plant.u": "pull.y", "pull.u": "plant.N"})     # signals="array"
    x0 = loop.initial_state(plant=plant.model.initial_state((1.0, 0.0, 0.0)))
    sol = hybrid.solve(loop, x0, (0.0, 20.0), 10, rtol=1e-9, atol=1e-11)
    assert str(sol.termination) == "T_END" and sol.jump_count == 0
    # independent check: surge is decoupled for cs3 (linear damping, no Coriolis), so
    # N' = u, m11 u' = -d11 u + tau, T tau' = -k N - tau  (thesis 2.5-2.6, 5.1-5.2)
    v, T = plant.model.vessel, plant.model.thrusters.time_constant[0]
    m11, d11 = v.M[0, 0], v.D[0, 0]
    ref = solve_ivp(lambda t, y: [y[1], (-d11 * y[1] + y[2]) / m11, (-k * y[0] - y[2]) / T], (0.0, 20.0),
                    [1.0, 0.0, 0.0], rtol=1e-10, atol=1e-12)
    iN, iu = loop.state_names.index("plant.N"), loop.state_names.index("plant.u_b")
    assert sol.x[-1, iN] == pytest.approx(ref.y[0, -1], abs=1e-6)
    assert sol.x[-1, iu] == pytest.approx(ref.y[1, -1], abs=1e-6)
    assert sol.x[-1, iN] < 0.9                      # it did move towards N = 0


def test_make_plant_keywords_and_scale():
    from docking.presets import get_vessel
    psv = get_vessel("psv")
    p2 = docking.make_plant(vessel="cs3", scale=30.0)
    assert psv.vessel().L_pp == pytest.approx(p2.model.vessel.L_pp)
    assert psv.thruster_params().tau_max == pytest.approx(p2.model.tau_max)
    # the full-size preset in the default model-scale geometry is refused with what to set
    with pytest.raises(ConfigError, match=r"vessel.preset: psv is 68.25 m long .* quay.position = \[90, 150\]"):
        docking.make_plant(vessel="psv")
    with pytest.raises(ConfigError, match="vessel.preset: must be one of cs3, cybership2, psv"):
        docking.make_plant(vessel="tugboat")
    with pytest.raises(ConfigError, match=r"scale: must be in \[0.001, 1\] \(for vessel.preset psv"):
        docking.make_plant(vessel="psv", scale=2.0)


# -- an outside vessel preset --------------------------------------------------------------------
def test_outside_vessel_preset_is_one_registration(registered):
    assert "big_cs3" in registry.VESSELS.names()
    res = docking.run("s1_unb1_reset05", overrides={"vessel.preset": "big_cs3", "sim.t_end": 150.0})
    cs3 = docking.run("s1_unb1_reset05", overrides={"sim.t_end": 150.0})
    assert res.loop.vessel.L_pp == pytest.approx(1.5 * cs3.loop.vessel.L_pp)
    # thrusters default to cs3's Froude-scaled by the length ratio: forces x 1.5^3, moments x 1.5^4
    assert res.loop.plant.tau_max == pytest.approx((10 * 1.5 ** 3, 10 * 1.5 ** 3, 12 * 1.5 ** 4))
    # windage by length squared
    assert res.loop.plant.windage.A_Fw == pytest.approx(cs3.loop.plant.windage.A_Fw * 1.5 ** 2)
    assert res.metrics["berthing_time"] is not None
    # the preset's full-size ratio reaches the closed loop's table
    from docking.closed_loop import PRESET_SCALE
    assert PRESET_SCALE["big_cs3"] == 20.0


# -- campaigns and envelopes ---------------------------------------------------------------------
def test_outside_controller_and_vessel_in_a_campaign_in_process(registered, tmp_path):
    tasks = [{"control.controller": "transit_test", "sim.t_end": 100.0, "mission.final": [0.0, 0.0, d]}
             for d in (90.0, 180.0)]
    tasks.append({"vessel.preset": "big_cs3", "sim.t_end": 150.0})
    s = run_tasks(tasks, tmp_path / "c.db", base="s1_unb1_reset05", workers=0, progress=False)
    rows = load_results(tmp_path / "c.db", full=True)
    assert len(rows) == 3 and all(r["status"] in ("ok", "failed") for r in rows), rows
    names = sorted(tuple(m["name"] for m in r["result"]["modes"]) for r in rows)
    assert names == [("DP", "berthing"), ("transit", "station keeping"), ("transit", "station keeping")]
    assert s is not None


def test_outside_controller_and_vessel_on_spawned_workers_by_reference(tmp_path):
    # spawned workers do not see registrations of this process: "module:attribute" reaches them
    tasks = [{"control.controller": REF, "sim.t_end": 100.0},
             {"vessel.preset": "tests.docking.own_controller:BIG_CS3"}]
    run_tasks(tasks, tmp_path / "w.db", base="s1_unb1_reset05", workers=2, progress=False)
    rows = load_results(tmp_path / "w.db", full=True)
    assert sorted(r["status"] for r in rows) == ["ok", "ok"], rows
    modes = sorted(tuple(m["name"] for m in r["result"]["modes"]) for r in rows)
    assert modes == [("DP", "berthing", "UNB1"), ("transit", "station keeping")]


def test_outside_controller_in_an_envelope(tmp_path):
    methods = [("push_off", {"control.controller": PUSH_OFF})]
    res = envelope("s2_unb1_reset05", [45, 225], methods, operation="unberthing", speeds=(0.0, 8.0), tol=1.0,
                   db=tmp_path / "e.db", workers=0, quasi=False, check_below=0)
    off, onto = res.row("push_off", 45), res.row("push_off", 225)
    # wind from the north-east blows off the quay (which lies north and east): it never stops the push-off
    assert off.status == "above_range" and off.speed == 8.0
    # wind from the south-west presses the vessel onto the quay: the push-off is limited, by its clearance
    assert onto.status == "bracketed" and onto.limited_by == "clear_within"
    assert 0.0 < onto.speed < onto.first_fail <= onto.speed + 1.0


# -- plots of any run ----------------------------------------------------------------------------
def test_plots_name_the_modes_of_any_controller_and_take_a_bare_trajectory():
    pytest.importorskip("matplotlib")
    from docking import plots
    from docking.closed_loop import build
    from docking.scenario import load
    res = docking.run("s1_unb1_reset05", controller=REF, overrides={"sim.t_end": 60.0})
    fig = plots.plot_positions(res)
    strip = fig.axes[3]
    assert [t.get_text() for t in strip.get_yticklabels()] == ["transit", "station keeping"]
    assert strip.get_ylabel() == "mode"
    forces = plots.plot_forces(res)           # no DP output for this controller: commanded vs produced
    assert "produced" in forces.axes[0].get_title()
    # a closed loop solved by hand plots the same way
    loop = build(load("s1_unb2_reset05"), None)
    sol = loop.solve()
    traj = plots.trajectory(loop, sol)
    fig = plots.plot_positions(traj)
    assert [t.get_text() for t in fig.axes[3].get_yticklabels()] == ["DP", "berthing", "UNB2",
                                                                     "DP after hand-over", "abort"]
    assert plots.mode_names(traj)[3] == "UNB2" == plots.MODE_NAMES["UNB2"][3]


def test_tutorial_shows_the_shipped_example_verbatim():
    # docs/own-controller.md prints docking/examples/push_off.py; they must not drift apart
    import re
    from pathlib import Path
    root = Path(__file__).resolve().parents[2]
    doc = (root / "docs" / "own-controller.md").read_text()
    src = (root / "docking" / "examples" / "push_off.py").read_text()
    code = src.split('"""', 2)[2].lstrip("\n")                 # the file without its docstring
    first = re.findall(r"```python\n(.*?)```", doc, re.S)[0]
    assert first == code
    assert len(code.splitlines()) <= 75


# -- a new contact model and a new unberthing method: one class plus one registration -------------
def test_outside_contact_model_is_one_registration():
    from docking.contact.fender import FenderContact

    class StiffFender(FenderContact):
        """The fender with 4 x the default stiffness when the scenario gives none."""
        name = "stiff_fender"

        def configure(self, quay, thrusters, options):
            super().configure(quay, thrusters, options)
            if options.get("stiffness") is None:
                quay.stiffness *= 4.0

    registry.CONTACT_MODELS.register("stiff_fender", StiffFender())
    try:
        soft = docking.run("s1_unb1_reset05", overrides={"quay.model": "fender", "sim.t_end": 200.0})
        stiff = docking.run("s1_unb1_reset05", overrides={"quay.model": "stiff_fender", "sim.t_end": 200.0})
        assert stiff.loop.plant.quay.stiffness == pytest.approx(4.0 * soft.loop.plant.quay.stiffness)
        # same impact, 4 x stiffer spring: the deflection of an undamped spring scales as k^-1/2;
        # damping (unchanged c) makes the ratio a little smaller than 2
        ratio = soft.metrics["max_penetration"] / stiff.metrics["max_penetration"]
        assert 1.5 < ratio < 2.2
    finally:
        registry.CONTACT_MODELS.unregister("stiff_fender")


def test_outside_unberthing_method_is_one_registration():
    from docking.unberthing import UNB1, UnberthingMethod

    class Linger(UnberthingMethod):
        """UNB1's DP on the reset reference, under another name (a stand-in for a new method)."""
        name = "LINGER"
        modes = ("linger",)
        dp_active = True

    registry.UNBERTHING_METHODS.register("LINGER", Linger())
    try:
        a = docking.run("s1_unb1_reset05", overrides={"unberthing.method": "LINGER"})
        b = docking.run("s1_unb1_reset05")
        assert [m["name"] for m in a.modes] == ["DP", "berthing", "linger"]
        assert a.metrics["clear_time"] == pytest.approx(b.metrics["clear_time"], rel=1e-12)
        assert UNB1.mode_names() == ("DP", "berthing", "UNB1", "abort")
    finally:
        registry.UNBERTHING_METHODS.unregister("LINGER")


def test_outside_controller_reads_the_observer_estimates_with_control_observer():
    res = docking.run("s1_unb1_reset05", controller=REF, overrides={"sim.t_end": 60.0, "control.observer": True})
    conn = dict((dst, src) for src, dst in res.loop.system.connections)
    assert conn["transit.N"] == "observer.N_hat" and conn["transit.r_b"] == "observer.r_hat"
    assert conn["transit.t"] == "plant.t"                   # not estimated: from the plant
    assert res.modes[1]["name"] == "station keeping"


def test_entry_point_group_adds_controllers(monkeypatch):
    from importlib import metadata

    class EP:
        name = "from_ep"

        def load(self):
            return TRANSIT

    def entry_points(group=None):
        return [EP()] if group == "docking.controllers" else []

    monkeypatch.setattr(registry.metadata, "entry_points", entry_points)
    reg = registry.Registry("controller", "control.controller", entry_point_group="docking.controllers")
    assert reg.names() == ("from_ep",) and reg.get("from_ep") is TRANSIT
    assert not reg.is_local("from_ep")          # installed: a campaign worker's scan finds it too
    assert metadata is registry.metadata


def test_quasi_static_envelope_of_another_controller_says_to_pass_quasi_false(tmp_path):
    methods = [("push_off", {"control.controller": PUSH_OFF})]
    with pytest.raises(ConfigError, match="quasi: the quasi-static balance is the thesis controller.s.*pass quasi=False"):
        envelope("s2_unb1_reset05", [45], methods, speeds=(0.0, 1.0), tol=1.0, db=tmp_path / "e.db", workers=0,
                 check_below=0)


def test_a_preset_whose_params_are_not_vessel_params_names_the_key():
    docking.register_vessel(docking.VesselPreset(name="bad_v", params=lambda: None))
    try:
        with pytest.raises(ConfigError, match="vessel.preset: bad_v: params.. must return a docking.vessel.VesselParams"):
            docking.run("s1_unb1_reset05", {"vessel.preset": "bad_v"})
    finally:
        registry.VESSELS.unregister("bad_v")


def test_a_reference_to_the_wrong_kind_of_object_names_the_key():
    for ov, needle in [({"quay.model": "docking.contact.rigid:RigidContact"},
                        "quay.model: 'docking.contact.rigid:RigidContact' is the class RigidContact, not a contact model"),
                       ({"unberthing.method": "math:pi"}, "unberthing.method: 'math:pi' is a float, not an unberthing method"),
                       ({"vessel.preset": "docking.presets:VesselPreset"}, "is the class VesselPreset, not a vessel preset")]:
        with pytest.raises(ConfigError) as e:
            docking.run("s1_unb1_reset05", {**ov, "sim.t_end": 5.0})
        assert needle in str(e.value)
    docking.run("s1_unb1_reset05", {"quay.model": "docking.contact.rigid:RIGID", "sim.t_end": 5.0})   # an instance


def _fresh_python(code):
    import os
    import subprocess
    import sys
    import textwrap
    from pathlib import Path
    root = Path(__file__).resolve().parents[2]
    out = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                         cwd=root, env={**os.environ, "PYTHONPATH": str(root)})
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr[-2000:]


def test_registering_a_builtin_name_before_first_use_and_twice():
    # before the built-ins load: with replace=True it stays, and every run works (a ValueError
    # from inside the built-in module's import broke every run)
    _fresh_python("""
        from docking import registry
        from docking.contact import ContactModel
        class Mine(ContactModel):
            name = "rigid"
        mine = Mine()
        registry.CONTACT_MODELS.register("rigid", mine, replace=True)
        import docking
        docking.run("s1_unb1_reset05", {"sim.t_end": 5.0})
        assert registry.CONTACT_MODELS.get("rigid") is mine
        assert set(registry.CONTACT_MODELS.names()) == {"step", "rigid", "fender", "hull"}
        print("ok")
    """)
    # without replace=True it is refused at the call (the built-ins load first), and every run works
    _fresh_python("""
        from docking import registry
        try:
            registry.VESSELS.register("psv", object())
        except ValueError as exc:
            assert "vessel preset 'psv' is registered already; pass replace=True" in str(exc), exc
        else:
            raise AssertionError("not refused")
        import docking
        docking.run("s1_unb1_reset05", {"sim.t_end": 5.0})
        print("ok")
    """)
    # a built-in that another module imports first (UNB1: docking.api -> closed_loop -> supervisor)
    _fresh_python("""
        from docking import registry
        from docking.unberthing import UnberthingMethod
        class Mine(UnberthingMethod):
            name = "UNB1"
        mine = Mine()
        registry.UNBERTHING_METHODS.register("UNB1", mine, replace=True)
        import docking
        assert registry.UNBERTHING_METHODS.get("UNB1") is mine
        assert registry.UNBERTHING_METHODS.is_local("UNB1") and not registry.UNBERTHING_METHODS.is_local("UNB2")
        print("ok")
    """)
    # a notebook cell run twice: the same registration again is no conflict
    def factory(config, plant):
        return None
    try:
        docking.register_controller("twice_ctrl", factory)
        docking.register_controller("twice_ctrl", factory)
        with pytest.raises(ValueError, match="registered already"):
            docking.register_controller("twice_ctrl", lambda config, plant: None)
    finally:
        registry.CONTROLLERS.unregister("twice_ctrl")


def test_a_name_registered_by_a_script_is_refused_for_campaign_workers_before_any_run(tmp_path):
    # spawned workers never run the script's registration: every run failed there
    from docking.examples.push_off import PUSH_OFF
    docking.register_controller("script_ctrl", PUSH_OFF)
    try:
        assert registry.CONTROLLERS.is_local("script_ctrl") and not registry.CONTROLLERS.is_local("thesis")
        task = [{"control.controller": "script_ctrl", "sim.t_end": 5.0}]
        with pytest.raises(ConfigError, match="control.controller: 'script_ctrl' is registered in this process only"):
            run_tasks(task, tmp_path / "w.db", base="s2_unb1_reset05", workers=1, progress=False)
        assert not (tmp_path / "w.db").exists() or not load_results(tmp_path / "w.db")
        with pytest.raises(ConfigError, match=r"methods\[own\].control.controller: 'script_ctrl' is registered"):
            envelope("s2_unb1_reset05", [0], [("own", {"control.controller": "script_ctrl"})],
                     db=tmp_path / "e.db", workers=1, quasi=False)
        s = run_tasks(task, tmp_path / "p.db", base="s2_unb1_reset05", workers=0, progress=False)
        assert s.done == 1 and s.errored == 0                 # in-process: the registration is there
    finally:
        registry.CONTROLLERS.unregister("script_ctrl")


def test_the_shipped_contact_model_and_unberthing_method_are_one_file_each(tmp_path):
    # docs/own-controller.md's two examples: by reference, in-process and on a spawned worker
    wall = {"quay.model": "docking.examples.spring_wall:SPRING_WALL"}
    push = {"unberthing.method": "docking.examples.dp_push:DP_PUSH"}
    try:
        _shipped_examples(tmp_path, wall, push)
    finally:                    # their imports registered the names: leave the registries as found
        registry.CONTACT_MODELS.unregister("spring_wall")
        registry.UNBERTHING_METHODS.unregister("DP_PUSH")


def _shipped_examples(tmp_path, wall, push):
    a, b, thesis = docking.run("s1_unb1_reset05", wall), docking.run("s1_unb1_reset05", push), docking.run("s1_unb1_reset05")
    assert a.success and b.success
    assert a.loop.plant.quay.model == "spring_wall" and 0 < a.metrics["max_penetration"] < 0.01
    assert a.metrics["impact_speed"] == pytest.approx(thesis.metrics["impact_speed"], rel=0.2)
    assert [m["name"] for m in b.modes] == ["DP", "berthing", "DP push"]
    assert b.metrics["clear_time"] != thesis.metrics["clear_time"]
    s = run_tasks([{**wall, "sim.t_end": 150.0}, {**push, "sim.t_end": 260.0}], tmp_path / "x.db",
                  base="s1_unb1_reset05", workers=1, progress=False)
    assert s.done == 2 and s.errored == 0
    with pytest.raises(ConfigError, match="quasi: the quasi-static balance knows the unberthing methods UNB1 "
                                          "and UNB2, not 'DP_PUSH'"):
        envelope("s2_unb1_reset05", [180], [("push", push)], db=tmp_path / "e.db", workers=0)
    assert not (tmp_path / "e.db").exists()                      # refused before any run
