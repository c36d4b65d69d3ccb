"""The typed scenario schema: one declaration per key, and everything derived from it."""

import math
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from hypothesis import given, strategies as st

from docking import registry, scenario, schema
from docking.cli import main
from docking.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]
NUMERIC = ("float", "vector", "angles", "float_or_3")


def test_docs_scenario_keys_is_generated_from_the_schema():
    text = (ROOT / "docs" / "scenario-keys.md").read_text(encoding="utf-8")
    assert text == schema.markdown(), (
        "docs/scenario-keys.md is stale: python -m docking keys --markdown > docs/scenario-keys.md")


def test_every_key_declared_once_with_its_unit_source_and_default():
    names = [k.name for k in schema.KEYS]
    assert len(names) == len(set(names))
    for k in schema.KEYS:
        assert k.source, k.name
        assert k.doc, k.name
        if k.kind in NUMERIC and k.name not in ("scale",) and k.dim not in (None, 0):
            assert k.unit, f"{k.name} scales with lambda^{k.dim} but has no unit"
        if k.default is not None:                      # every default passes its own check
            assert schema.check_value(k.name, k.default) == k.default or k.kind in NUMERIC
    # the defaults are the resolved empty scenario
    assert scenario.resolve({}) == {**schema.defaults(), "name": "custom"}
    assert scenario.DEFAULTS == schema.defaults()


def test_the_controller_key_exists_with_the_thesis_default():
    assert scenario.load("s1_unb1_reset05")["control"]["controller"] == "thesis"
    assert scenario.load("s1_unb1_reset05", {"control.controller": "mypkg.ctl:factory"})["control"][
        "controller"] == "mypkg.ctl:factory"
    with pytest.raises(ConfigError, match=r"control.controller: must be a registered controller \(thesis"):
        scenario.load("s1_unb1_reset05", {"control.controller": "no such thing"})


@pytest.mark.parametrize("key, reg", [("vessel.preset", registry.VESSELS),
                                      ("quay.model", registry.CONTACT_MODELS),
                                      ("unberthing.method", registry.UNBERTHING_METHODS)])
def test_choice_lists_are_read_from_the_registries(key, reg):
    assert schema.SCHEMA[key].allowed_choices() == reg.names()
    entry = reg.get(reg.names()[0])
    reg.register("zz_test_entry", entry)
    try:
        assert "zz_test_entry" in schema.SCHEMA[key].allowed_choices()
        assert schema.check_value(key, "zz_test_entry") == "zz_test_entry"
        assert "zz_test_entry" in schema.markdown()
    finally:
        reg.unregister("zz_test_entry")
    with pytest.raises(ConfigError, match=f"{key}: must be one of"):
        schema.check_value(key, "zz_test_entry")


def test_froude_scaling_follows_the_declared_dimensions():
    lam = 4.0
    cfg = scenario.load("s2_unb2_sw1", {"scale": lam, "quay.model": "fender", "quay.stiffness": 100.0,
                                        "quay.damping": 10.0, "thrusters.tau_max": [10, 10, 12]})
    s = scenario.scaled(cfg)
    for k in schema.KEYS:
        v, w = scenario.get_key(cfg, k.name), scenario.get_key(s, k.name)
        if k.dim in (None, 0) or v is None:
            assert w == v or k.name == "scale", k.name
            continue
        dims = k.dim if isinstance(k.dim, tuple) else (k.dim,) * (len(v) if isinstance(v, list) else 1)
        vs = v if isinstance(v, list) else [v]
        ws = w if isinstance(w, list) else [w]
        for x, y, d in zip(vs, ws, dims):
            if isinstance(x, list):               # a list of points (ferry.waypoints): every coordinate
                assert y == pytest.approx([c * lam ** d for c in x]), k.name
                continue
            assert y == pytest.approx(x * lam ** d), k.name
    assert s["quay"]["stiffness"] == pytest.approx(1600.0)          # N/m: F/L = lambda^2
    assert s["thrusters"]["tau_max"] == pytest.approx([640, 640, 3072])


@pytest.mark.parametrize("name", [n for n, _ in scenario.list_scenarios()])
def test_show_prints_toml_that_loads_back_to_the_same_scenario(name, capsys, tmp_path):
    assert main(["show", name, "--set", "wind.speed=1.25", "--set", "description=\"a \\\"quoted\\\" \\t tab\""]) == 0
    text = capsys.readouterr().out
    f = tmp_path / "again.toml"
    f.write_text(text, encoding="utf-8")
    assert scenario.load(str(f)) == scenario.load(name, {"wind.speed": 1.25,
                                                        "description": 'a "quoted" \t tab'})


def test_keys_lists_a_table_and_refuses_an_unknown_one(capsys):
    assert main(["keys", "wind"]) == 0
    out = capsys.readouterr().out
    assert "wind.speed  (" in out and "wind.f_max  (" in out and "sim.t_end  (" not in out
    assert "10.95" in out                                               # the real limit, not [0, inf]
    assert main(["keys", "nope"]) == 2
    assert "TABLE: must be one of" in capsys.readouterr().err


@pytest.mark.parametrize("override, key, needle", [
    ({"start.pose": [4, 0, 0]}, "start.pose", "1 m past the wall quay.beta[0] = 0 deg"),
    ({"quay.beta": [0, 180]}, "quay.beta", "enclose no water"),
    ({"quay.beta": [0, 120, 240]}, "quay.beta", "enclose no water"),
    ({"quay.beta": [0, 0]}, "quay.beta", "walls 0 and 1 are one wall"),
    ({"quay.beta": [90, 360, -270]}, "quay.beta", "walls 0 and 2 are one wall"),
    ({"vessel.preset": "psv"}, "vessel.preset", "write them at the psv's size"),
    ({"scale": 0.001}, "scale", "must be in [0.03, 30] (for vessel.preset cs3"),
    ({"wind.speed": 11.0}, "wind.speed", "must be in [0, 10.95] m/s"),
    ({"wind.speed": -1}, "wind.speed", "must be in [0, 10.95] m/s"),
    ({"sim.t_end": 1e9}, "sim.t_end", "set sim.allow_long = true"),
    ({"sim.t_end": 5000}, "sim.t_end", "must be in (0, 3600] s"),
    ({"sim.max_step": 1e-12}, "sim.max_step", "must be >= sim.t_end/50,000 = 0.008 s"),
    ({"wind.f_max": 1e-300}, "wind.f_max", "must be in [1e-06, 5] Hz"),
    ({"wind.spectrum": "norsok", "wind.f_max": 1e-5}, "wind.f_max", "one gust period must fit in the run"),
    ({"wind.spectrum": "norsok", "wind.f_max": 5.0, "sim.allow_long": True, "sim.t_end": 9e5,
      "sim.max_step": 100.0}, "sim.t_end", "the gust record needs"),
    ({"quay.model": "fender", "quay.stiffness": 1e300}, "quay.stiffness", "must be in (0, 1e+12] N/m"),
    ({"quay.model": "fender", "quay.stiffness": 1e9}, "quay.stiffness", "sqrt(k/m) above 100 rad/s"),
    ({"control.ref_omega": 1e308}, "control.ref_omega", "must be in (0, 10] rad/s"),
    ({"current.speed": 1e308}, "current.speed", "must be in [0, 0.9128] m/s"),
    ({"current.speed": 1.0}, "current.speed", "5 m/s full scale (beyond any tidal current at a quay) for the 1:30 cs3"),
    ({"start.pose": [1e300, 0, 0]}, "start.pose[0]", "must be in [-1e+05, 1e+05] m"),
    ({"quay.position": [1e300, 0]}, "quay.position[0]", "must be in [-1e+05, 1e+05] m"),
    ({"start.pose": [0, 0, 1e300]}, "start.pose[2]", "must be in [-360, 360] deg"),
    ({"quay.beta": list(range(10_000))}, "quay.beta", "(10000 entries)"),
])
def test_cross_field_and_plausibility_checks_name_the_key(override, key, needle):
    with pytest.raises(ConfigError) as info:
        scenario.load("s1_unb1_reset05", override)
    assert info.value.field == key
    assert needle in str(info.value)
    assert len(str(info.value)) < 400                                    # a long list is not echoed whole


def test_the_bounds_can_be_lifted_where_a_user_may_want_more():
    cfg = scenario.load("s1_unb1_reset05", {"sim.t_end": 5000, "sim.allow_long": True})
    assert cfg["sim"]["t_end"] == 5000.0
    psv = scenario.load("s1_unb1_reset05", {"vessel.preset": "psv", "quay.position": [90, 150],
                                            "mission.berth": [90, 150, 90], "scale": 1.0})
    assert psv["vessel"]["preset"] == "psv"
    # a full-scale psv may take 60 m/s of wind (the 1:30 cs3 only 60/sqrt(30))
    assert scenario.load("s1_unb1_reset05", {"vessel.preset": "psv", "quay.position": [90, 150],
                                             "wind.speed": 59.0})["wind"]["speed"] == 59.0


def test_free_directions_is_the_open_half_plane_test():
    assert schema._free_directions([0, 90]) and schema._free_directions([0])
    assert schema._free_directions([0, 179]) and not schema._free_directions([0, 180])
    assert not schema._free_directions([10, 130, 250]) and schema._free_directions([10, 130])
    assert schema._free_directions([-90, 0, 80])


def test_show_value_cuts_long_values():
    assert schema.show_value([1, 2]) == "[1, 2]"
    s = schema.show_value(list(range(10_000)))
    assert len(s) < 100 and s.endswith("(10000 entries)")
    assert math.isfinite(len(schema.show_value("x" * 10**6)))


def test_docs_scenario_keys_command_output_matches(tmp_path):
    p = subprocess.run([sys.executable, "-m", "docking", "keys", "--markdown"], capture_output=True, text=True,
                       timeout=120, cwd=ROOT)
    assert p.returncode == 0 and p.stdout == schema.markdown()
    tomllib.loads(scenario.dumps(scenario.load("s1_unb1_reset05")))


def test_a_vessel_registered_from_outside_is_validated_too():
    from docking import VesselPreset, register_vessel, vessel
    register_vessel(VesselPreset(name="zz_tug", params=lambda: vessel.preset("cybership2"), scale=1.0,
                                 source="test: cybership2's parameters read as a full-size vessel"))
    try:
        cfg = scenario.load("s1_unb1_reset05", {"vessel.preset": "zz_tug"})
        assert cfg["vessel"]["preset"] == "zz_tug"
        # model scale 1 (full size), so 50 m/s of wind is plausible; on cybership2 (1:70) it is not
        with pytest.raises(ConfigError, match="wind.speed"):
            scenario.load("s1_unb1_reset05", {"vessel.preset": "cybership2", "wind.speed": 50})
        assert scenario.load("s1_unb1_reset05", {"vessel.preset": "zz_tug", "wind.speed": 50})
    finally:
        registry.VESSELS.unregister("zz_tug")


def test_an_empty_key_is_named_as_such(tmp_path):
    f = tmp_path / "empty.toml"
    f.write_text('"" = 1\n')
    with pytest.raises(ConfigError, match=r"^'': is not a scenario key \(an empty name\)"):
        scenario.load(str(f))


def test_a_controller_factory_from_python_is_accepted_and_shown_as_a_reference():
    cfg = scenario.load("s1_unb1_reset05", {"control.controller": test_free_directions_is_the_open_half_plane_test})
    assert cfg["control"]["controller"] is test_free_directions_is_the_open_half_plane_test
    assert ('controller = "tests.docking.test_schema:test_free_directions_is_the_open_half_plane_test"'
            in scenario.dumps(cfg))


@given(st.floats(min_value=1e-12, max_value=1e12, allow_nan=False) | st.floats(min_value=-1e12, max_value=-1e-12))
def test_a_shown_bound_lies_inside_the_range_it_bounds(v):
    from docking.schema import _fmt_bound
    hi, lo = float(_fmt_bound(v, True)), float(_fmt_bound(v, False))
    assert hi <= v <= lo
    assert abs(hi - v) <= 1e-3 * abs(v) and abs(lo - v) <= 1e-3 * abs(v)


def test_the_shown_current_limit_is_accepted():
    # 5 / sqrt(30) = 0.912871: '0.9129' was shown and then refused
    scenario.load("s1_unb1_reset05", {"current.speed": 0.9128})
    with pytest.raises(ConfigError, match=r"current.speed: must be in \[0, 0.9128\] m/s"):
        scenario.load("s1_unb1_reset05", {"current.speed": 0.9129})
