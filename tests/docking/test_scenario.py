
import pytest

from docking import scenario
from docking.errors import ConfigError


def test_every_shipped_scenario_loads_and_has_a_description():
    rows = [r for r in scenario.list_scenarios() if r[0].startswith(("s1_", "s2_"))]
    assert len(rows) == 13
    assert {n for n, _ in scenario.list_scenarios()} - {n for n, _ in rows} == {"ferry_shuttle"}
    for name, desc in rows:
        cfg = scenario.load(name)
        assert cfg["name"] == name and desc.startswith("Thesis S")


def test_thesis_setup_defaults():
    cfg = scenario.load("s2_unb2_sw1")
    assert cfg["quay"]["position"] == [3.0, 5.0] and cfg["quay"]["beta"] == [0.0, 90.0]
    assert cfg["mission"]["berth"] == [3.0, 5.0, 90.0] and cfg["mission"]["final"] == [0.0, 0.0, 180.0]
    assert cfg["mission"]["berth_switch_distance"] == 0.5 and cfg["mission"]["quay_time"] == 100.0
    assert cfg["wind"] == {"speed": 2.7, "direction_from": 180.0, "onset": 180.0, "spectrum": "none", "seed": 0,
                           "f_max": 0.2, "shelter_height": 0.0}
    assert cfg["unberthing"]["method"] == "UNB2" and cfg["unberthing"]["switch"] == "SW1"


def test_overrides_are_parsed_like_toml_values():
    cfg = scenario.load("s1_unb1_reset05", {"wind.speed": "3.5", "unberthing.method": "UNB2",
                                            "unberthing.wind_feedforward": "true",
                                            "unberthing.reset_distance": "none", "quay.beta": "[10, 100]"})
    assert cfg["wind"]["speed"] == 3.5 and cfg["unberthing"]["method"] == "UNB2"
    assert cfg["unberthing"]["wind_feedforward"] is True and cfg["unberthing"]["reset_distance"] is None
    assert cfg["quay"]["beta"] == [10.0, 100.0]


@pytest.mark.parametrize("key, value, match", [
    ("wind.sped", "3", r"wind.sped: unknown scenario key; keys of \[wind\]: direction_from"),
    ("wind.speed", "-1", r"wind.speed: must be in \[0, 10.95\] m/s \(60 m/s full scale"),
    ("unberthing.method", "UNB3", "unberthing.method: must be one of UNB1, UNB2"),
    ("start.pose", "[1, 2]", r"start.pose: must be a list of 3 numbers"),
    ("control.observer", "maybe", "control.observer: must be true or false"),
    ("wind.seed", "1.5", "wind.seed: must be a non-negative integer"),
    ("nosuch.key", "1", "nosuch.key: unknown scenario key; tables:"),
    ("quay.model", "soft", "quay.model: must be one of step, rigid, fender, hull"),
])
def test_bad_values_name_the_key_and_what_is_allowed(key, value, match):
    with pytest.raises(ConfigError, match=match):
        scenario.load("s1_unb1_reset05", {key: value})


def test_unknown_scenario_lists_the_known_ones():
    with pytest.raises(ConfigError, match="unknown scenario 'nope'; known: ferry_shuttle, s1_unb1_noreset"):
        scenario.load("nope")


def test_adaptive_reset_only_with_unb1():
    with pytest.raises(ConfigError, match="unberthing.adaptive_reset"):
        scenario.load("s2_unb2_sw1", {"unberthing.adaptive_reset": "true"})


def test_froude_scaling_exponents():
    cfg = scenario.load("s2_unb2_sw1", {"scale": "4", "berthing.bias": "1"})
    s = scenario.scaled(cfg)
    assert s["quay"]["position"] == [12.0, 20.0]                     # lengths x lambda
    assert s["mission"]["berth"] == [12.0, 20.0, 90.0]               # angles unchanged
    assert s["mission"]["quay_time"] == 200.0                        # times x sqrt(lambda)
    assert s["wind"]["speed"] == pytest.approx(5.4)                  # speeds x sqrt(lambda)
    assert s["berthing"]["bias"] == 64.0                             # forces x lambda^3
    assert s["control"]["dp_omega"] == pytest.approx(0.15)           # rad/s / sqrt(lambda)
    assert s["unberthing"]["feedforward_bias"] == [0.0, 0.0, 0.0]
    assert cfg["quay"]["position"] == [3.0, 5.0]                     # the config itself is untouched


def test_toml_file_path(tmp_path):
    p = tmp_path / "mine.toml"
    p.write_text('description = "mine"\n[wind]\nspeed = 1.0\n')
    cfg = scenario.load(str(p))
    assert cfg["name"] == "mine" and cfg["wind"]["speed"] == 1.0
    bad = tmp_path / "bad.toml"
    bad.write_text("[wind\n")
    with pytest.raises(ConfigError, match="is not valid TOML"):
        scenario.load(str(bad))


def test_scenario_and_campaign_files_are_read_by_one_reader(tmp_path):
    # a scenario file saved with a UTF-8 byte-order mark (Windows editors) reads like one without;
    # before, only campaign files skipped the mark and a scenario failed "not valid TOML"
    from docking.campaign import Campaign
    from docking.scenario import read_toml
    text = 'name = "bom"\n[wind]\nspeed = 1.5\n'
    f = tmp_path / "bom.toml"
    f.write_bytes(b"\xef\xbb\xbf" + text.encode())
    assert read_toml(f) == {"name": "bom", "wind": {"speed": 1.5}}
    assert scenario.load(str(f))["wind"]["speed"] == 1.5
    for data, needle in [(text.encode() + b"\x00", "NUL"), (text.encode("utf-16"), "UTF-16"),
                         (b"[wind\n", "not valid TOML")]:
        f.write_bytes(data)
        for what, read in (("scenario", lambda: scenario.load(str(f))), ("campaign", lambda: Campaign.from_toml(f))):
            with pytest.raises(ConfigError, match=needle) as exc:
                read()
            assert str(f) in str(exc.value), what
    (tmp_path / "d.toml").mkdir()
    with pytest.raises(ConfigError, match="not a campaign file"):
        Campaign.from_toml(tmp_path / "d.toml")


def test_a_text_key_keeps_a_number_like_value_as_its_text():
    # name=2024 was read as the TOML integer 2024 and refused ("name: must be a string"); a quoted
    # "2024" reads the same, and a number key still reads a number from text
    from docking.scenario import parse_values
    assert parse_values({"name": "2024", "description": "true", "wind.speed": "3"}) == \
        {"name": "2024", "description": "true", "wind.speed": 3}
    assert parse_values({"name": '"2024"'}) == {"name": "2024"}
    cfg = scenario.load("s2_unb2_sw1", {"name": "2024", "description": "1e3"})
    assert cfg["name"] == "2024" and cfg["description"] == "1e3"


def test_a_scenario_file_whose_name_is_a_number_is_refused(tmp_path):
    # a file's values are TOML as written: name = 1 is a number, not a name (--set keeps text)
    f = tmp_path / "n.toml"
    f.write_text('name = 1\n[wind]\nspeed = 1.0\n')
    with pytest.raises(ConfigError, match="name: must be a string"):
        scenario.load(str(f))
