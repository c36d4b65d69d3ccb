"""The docking command line: contracts of docs/design.md §6."""

import json
import os
import subprocess
import sys

import pytest

from docking.cli import main

JSON_KEYS = {"scenario", "success", "termination", "modes", "jumps", "metrics", "wall_time_s", "config"}
METRIC_KEYS = {"berthing_time", "first_contact_time", "impact_speed", "max_bounce", "unberthing_start",
               "clear_time", "recontact", "recontact_speed", "max_thrust_utilisation", "final_pose_error"}


def test_list_names_every_scenario(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 14           # the 13 thesis cases and ferry_shuttle (docking/ferry.py)
    assert out[0].split()[0] == "ferry_shuttle" and out[1].split()[0] == "s1_unb1_noreset" and "Fig. 5.5" in out[1]


def test_run_json_contract(capsys):
    assert main(["run", "s1_unb1_reset05", "--set", "sim.t_end=260", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert JSON_KEYS <= set(data)
    assert METRIC_KEYS <= set(data["metrics"])
    assert data["scenario"] == "s1_unb1_reset05"
    assert data["termination"] == "T_END"
    assert [m["sup"] for m in data["modes"]] == [1, 2, 3]
    assert data["config"]["sim"]["t_end"] == 260.0            # the resolved scenario, with the override
    assert data["metrics"]["berthing_time"] == pytest.approx(133.07, abs=0.05)
    assert data["metrics"]["clear_time"] is None or data["metrics"]["clear_time"] > 233.0


@pytest.mark.parametrize("argv, needle", [
    (["run", "nope"], "scenario: unknown scenario 'nope'"),
    (["run", "s1_unb1_reset05", "--set", "wind.speed=-1"], "wind.speed: must be in [0, 10.95] m/s"),
    (["run", "s1_unb1_reset05", "--set", "wind.sped=1"], "wind.sped: unknown scenario key"),
    (["run", "s1_unb1_reset05", "--set", "windspeed"], "--set: expects KEY=VALUE"),
    (["run", "s1_unb1_reset05", "--bogus"], "unrecognized arguments: --bogus"),
    (["frobnicate"], "invalid choice: 'frobnicate'"),
])
def test_bad_input_exits_2_with_one_line(argv, needle):
    p = subprocess.run([sys.executable, "-m", "docking", *argv], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert needle in lines[0] and lines[0].startswith("docking: error: ")
    assert "Traceback" not in p.stderr


def test_run_human_summary_and_plot(tmp_path, capsys):
    png = tmp_path / "fig.png"
    assert main(["run", "s2_unb2_sw2", "--set", "sim.t_end=320", "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("s2_unb2_sw2: FAILED (aborted): unberthing aborted at t = ")
    assert "abort_cause              slide" in out and "slide_distance" in out
    assert "sup 4 at" not in out or "sup 3 at 233.1 s" in out
    assert png.stat().st_size > 20_000
    from PIL import Image
    with Image.open(png) as im:
        assert im.size[0] > 800


def test_campaign_command_runs_and_resumes(tmp_path, capsys):
    f = tmp_path / "tiny.toml"
    f.write_text('[campaign]\nbase = "s1_unb1_reset05"\nname = "tiny"\n\n[[axis]]\nkey = "wind.speed"\n'
                 'values = [0.0, 1.0]\n\n[fixed]\n"sim.t_end" = 240.0\n')
    assert main(["campaign", str(f), "--workers", "0", "--no-progress"]) == 0
    first = capsys.readouterr().out
    assert first.startswith("2 runs: 0 skipped") and "2 done" in first
    assert (tmp_path / "tiny.db").exists()
    assert main(["campaign", str(f), "--workers", "0", "--no-progress"]) == 0
    assert capsys.readouterr().out.startswith("2 runs: 2 skipped")


# ---------------------------------------------------------------------------------------------
# issue 11: the corpus of hostile inputs, each refused with exit 2 and one line naming the culprit
# ---------------------------------------------------------------------------------------------
def _files(tmp_path):
    (tmp_path / "utf16.toml").write_bytes('[wind]\nspeed = 1.0\n'.encode("utf-16"))
    (tmp_path / "latin1.toml").write_bytes('description = "café"\n'.encode("latin-1"))
    (tmp_path / "binary.toml").write_bytes(bytes(range(256)) * 4)
    (tmp_path / "bad.toml").write_text("[wind\nspeed = = 1\n")
    (tmp_path / "folder.toml").mkdir()
    (tmp_path / "afile").write_text("x")
    (tmp_path / "deep.toml").write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    if os.path.exists(os.devnull):
        (tmp_path / "device.toml").symlink_to(os.devnull)      # not a regular file


CORPUS = [
    (["run", "s1_unb1_reset05", "--set", "start.pose=[4,0,0]"], "start.pose: [4.0, 0.0, 0.0] is 1 m past the wall"),
    (["run", "s1_unb1_reset05", "--set", "quay.beta=[0,180]"], "quay.beta: the walls through quay.position enclose"),
    (["run", "s1_unb1_reset05", "--set", "control.ref_omega=1e308"], "control.ref_omega: must be in (0, 10] rad/s"),
    (["run", "{t}/utf16.toml"], "utf16.toml: is UTF-16 text; TOML files must be UTF-8"),
    (["run", "{t}/latin1.toml"], "latin1.toml: is not UTF-8 text"),
    (["run", "{t}/binary.toml"], "binary.toml: is not UTF-8 text"),
    (["run", "{t}/bad.toml"], "bad.toml: is not valid TOML"),
    (["run", "{t}/deep.toml"], "deep.toml: is not valid TOML"),
    (["run", "{t}/folder.toml"], "scenario: {t}/folder.toml is a folder"),
    (["run", "{t}"], "scenario: {t} is a folder"),
    (["run", "{t}/missing.toml"], "scenario: no such file"),
    (["run", "{t}/device.toml"], "device.toml is not a regular file"),
    (["run", "s1_unb1_reset05", "--plot", "{t}/fig.xyz"], "--plot: unknown format '.xyz'"),
    (["run", "s1_unb1_reset05", "--plot", ""], "--plot: needs a file name"),
    (["run", "s1_unb1_reset05", "--plot", "{t}/afile/fig.png"], "--plot: cannot create"),
    (["run", "s1_unb1_reset05", "--plot", "{t}"], "--plot: unknown format"),
    (["run", "s1_unb1_reset05", "--animate", "{t}/x.png"], "--animate: unknown format '.png' of"),
    (["reproduce", "--out", "{t}/afile"], "--out: {t}/afile is a file; give a folder"),
    (["reproduce", "--out", "{t}/afile/sub"], "--out: cannot create"),
    (["run", "s1_unb1_reset05", "--set", "sim.t_end=1e9"], "sim.t_end: must be in (0, 3600] s"),
    (["run", "s1_unb1_reset05", "--set", "sim.max_step=1e-12"], "sim.max_step: must be >= sim.t_end/50,000"),
    (["run", "s1_unb1_reset05", "--set", "start.pose=[1e300,0,0]"], "start.pose[0]: must be in [-1e+05, 1e+05] m"),
    (["run", "s1_unb1_reset05", "--set", "quay.position=[1e300,1e300]"], "quay.position[0]: must be in"),
    (["run", "s1_unb1_reset05", "--set", "current.speed=1e308"], "current.speed: must be in [0, 0.9128] m/s"),
    (["run", "s1_unb1_reset05", "--set", "quay.model=fender", "--set", "quay.stiffness=1e300"], "quay.stiffness"),
    (["run", "s1_unb1_reset05", "--set", "scale=0.001"], "scale: must be in [0.03, 30] (for vessel.preset cs3"),
    (["run", "s1_unb1_reset05", "--set", "wind.f_max=1e-300"], "wind.f_max: must be in [1e-06, 5] Hz"),
    (["run", "s1_unb1_reset05", "--set", "wind.spectrum=norsok", "--set", "sim.t_end=1e9"], "sim.t_end: must be"),
    (["run", "s1_unb1_reset05", "--set", "wind.speed=-1"], "wind.speed: must be in [0, 10.95] m/s"),
    (["run", "s1_unb1_reset05", "--set", "quay.beta=[" + ",".join(["1"] * 10_000) + "]"], "(10000 entries)"),
    (["run", "s1_unb1_reset05", "--set", "=3"], "--set: expects KEY=VALUE with a scenario key before '='"),
    (["run", "s1_unb1_reset05", "--set", "vessel.preset=psv"], "vessel.preset: psv is 68.25 m long"),
    (["run", "s1_unb1_reset05", "--set", "wind=3"], "wind: is a table"),
    (["run", "ferry_shuttle", "--set", "quay.model=hull"], "quay.model: the ferry's controller and metrics"),
    (["run", "s1_unb1_reset05", "--set", "wind.speed=nan"], "wind.speed: must be finite"),
    (["run", "s1_unb1_reset05", "--set", "wind.seed=-1"], "wind.seed: must be a non-negative integer"),
    (["run", "../../etc/passwd"], "scenario: no such file"),
    (["run", "a\nb"], "scenario: unknown scenario"),
    (["show", "nope"], "scenario: unknown scenario 'nope'"),
    (["keys", "nope"], "TABLE: must be one of"),
    (["keys", ""], "TABLE: must be one of (top level), vessel"),
    (["run", "s1_unb1_reset05", "--set", "name="], "name: must not be empty"),
    (["run", "s1_unb1_reset05", "--set", "description=a\nb"], "description: must be one line of text"),
    (["run", "s1_unb1_reset05", "--set", "quay.beta=[0,0]"], "quay.beta: walls 0 and 1 are one wall"),
    (["run", "s1_unb1_reset05", "--set", "control.controller=builtins:len"], "control.controller: 'builtins:len'"),
    (["envelope", "--out", ""], "--out: needs a folder name"),
    (["envelope", "--out", "{t}/e", "--db", ""], "--db: needs a file name"),
    (["envelope", "--out", "{t}/e", "--quantile", "0.5"], "--quantile: counts the gust seeds"),
    (["envelope", "--out", "{t}/e", "--speeds", "0:100"], "speeds: the top of the range, 100 m/s"),
    (["envelope", "--out", "{t}/e", "--set", "wind.speed=3"], "fixed.wind.speed: is set by the envelope"),
    (["envelope", "--out", "{t}/e", "--directions", "0:360:1e-6"], "directions: '0:360:1e-6' gives more than"),
]


@pytest.mark.parametrize("argv, needle", CORPUS, ids=[f"{i}-{c[0][-1][:30]}" for i, c in enumerate(CORPUS)])
def test_hostile_input_corpus_is_refused_with_one_line(argv, needle, tmp_path, capsys, monkeypatch):
    _files(tmp_path)
    monkeypatch.chdir(tmp_path)
    t = str(tmp_path)
    argv = [a.replace("{t}", t) for a in argv]
    assert main(argv) == 2
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1, cap.err
    assert lines[0].startswith("docking: error: ") and "internal error" not in lines[0]
    assert needle.replace("{t}", t) in lines[0]
    assert len(lines[0]) < 700
    assert not (tmp_path / "fig.png").exists()


def test_check_exits_1_when_a_criterion_fails(capsys):
    assert main(["run", "s2_unb2_sw2", "--set", "sim.t_end=320", "--check"]) == 1
    assert capsys.readouterr().out.startswith("s2_unb2_sw2: FAILED (aborted)")
    assert main(["run", "s2_unb2_sw2", "--set", "sim.t_end=320"]) == 0
    capsys.readouterr()
    assert main(["run", "s1_unb1_reset05", "--set", "sim.t_end=260", "--check"]) == 0


def test_mode_names_in_the_summary(capsys):
    assert main(["run", "s1_unb1_reset05", "--set", "sim.t_end=260"]) == 0
    line = [x for x in capsys.readouterr().out.splitlines() if x.startswith("modes: ")][0]
    from docking.api import run
    modes = run("s1_unb1_reset05", {"sim.t_end": 260}).modes
    assert line == "modes: " + ", ".join(f"{m.get('name') or 'sup %d' % m['sup']} at {m['t']:.1f} s" for m in modes)


def test_numpy_warnings_become_one_line_of_the_output(capsys, monkeypatch):
    import warnings

    import docking.api as api
    real = api.run

    def noisy(name, overrides=None):
        for _ in range(6):
            warnings.warn("overflow encountered in multiply", RuntimeWarning)
        return real(name, overrides)
    monkeypatch.setattr(api, "run", noisy)
    assert main(["run", "s1_unb1_reset05", "--set", "sim.t_end=100"]) == 0
    cap = capsys.readouterr()
    assert cap.err == ""
    assert [x for x in cap.out.splitlines() if x.startswith("warnings:")] == [
        "warnings: RuntimeWarning: overflow encountered in multiply (x6)"]
    assert main(["run", "s1_unb1_reset05", "--set", "sim.t_end=100", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["warnings"] == ["RuntimeWarning: overflow encountered in multiply (x6)"]


def test_an_unexpected_exception_is_one_line_not_a_traceback(capsys, monkeypatch):
    import docking.api as api

    def boom(name, overrides=None):
        raise ZeroDivisionError("float division by zero")
    monkeypatch.setattr(api, "run", boom)
    assert main(["run", "s1_unb1_reset05"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["docking: error: internal error in `docking run` (please report it): ZeroDivisionError: "
                   "float division by zero"]


def test_keyboard_interrupt_exits_130_with_one_line(capsys, monkeypatch):
    import docking.api as api

    def interrupted(name, overrides=None):
        raise KeyboardInterrupt
    monkeypatch.setattr(api, "run", interrupted)
    assert main(["run", "s1_unb1_reset05"]) == 130
    assert capsys.readouterr().err == "docking: interrupted\n"


def test_ctrl_c_in_a_real_process_exits_130_without_traceback():
    import signal
    import time
    # the child gets the default SIGINT action even where this process was started with SIGINT
    # ignored (a background job of a shell, nohup): Python then turns it into KeyboardInterrupt
    p = subprocess.Popen([sys.executable, "-m", "docking", "run", "s1_unb1_reset05", "--set", "sim.max_step=0.01"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(3.0)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert err.strip().splitlines() == ["docking: interrupted"]


def test_version(capsys):
    import re
    from pathlib import Path
    assert main(["--version"]) == 0
    pyproject = (Path(__file__).resolve().parents[2] / "pyproject.toml").read_text()
    assert capsys.readouterr().out.strip() == "docking " + re.search(r'^version = "(.+)"', pyproject, re.M).group(1)


def test_undecodable_argument_bytes_give_one_line():
    arg = b"s1_\xff\xfe.toml"
    p = subprocess.run([sys.executable.encode(), b"-m", b"docking", b"run", arg], capture_output=True, timeout=120)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(b"docking: error: scenario: no such file")


def test_a_valid_gust_f_max_is_not_refused_by_round_off(capsys):
    f = 3.8185052119564524                      # 0.2 / (0.2 / f) < f in floating point
    assert 0.2 / (0.2 / f) < f
    assert main(["run", "s1_unb1_reset05", "--set", "sim.t_end=20", "--set", f"wind.f_max={f}"]) == 0


@pytest.mark.parametrize("exc, line", [
    (IsADirectoryError(21, "Is a directory", "some/dir"), "docking: error: some/dir: Is a directory"),
    (UnicodeDecodeError("utf-8", b"\xba", 0, 1, "invalid start byte"),
     "docking: error: run: a file it was given is not UTF-8 text (byte 0xba at offset 0)"),
])
def test_file_errors_from_any_command_are_one_line(exc, line, capsys, monkeypatch):
    import docking.api as api

    def fails(name, overrides=None):
        raise exc
    monkeypatch.setattr(api, "run", fails)
    assert main(["run", "s1_unb1_reset05"]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [line]


def test_verdict_names_the_state_by_its_length():
    from docking.cli import _no_state
    msg = "Zeno: ...; stopped at t=205.1, j=2076, x=[3.0, 5.0, -1.5e-05, nan, inf, -inf, 2.0]"
    assert _no_state(msg) == "Zeno: ...; stopped at t=205.1, j=2076, x=[7 values]"
    assert _no_state("distances [1.0, 2.0] m") == "distances [1.0, 2.0] m"


def test_a_figure_warning_is_not_called_numerical_in_the_verdict(tmp_path, capsys, monkeypatch):
    import warnings as w

    from docking import plots

    real = plots.save

    def warn_and_save(fig, path, **kw):
        w.warn("constrained_layout not applied", UserWarning)
        return real(fig, path, **kw)
    monkeypatch.setattr(plots, "save", warn_and_save)
    rc = main(["run", "s2_unb2_sw1", "--set", "sim.t_end=5", "--plot", str(tmp_path / "x.png")])
    out = capsys.readouterr().out.splitlines()
    assert rc == 0 and out[0].startswith("s2_unb2_sw1: FAILED (berthed)")
    assert "numerical warnings" not in out[0]
    assert any(line.startswith("warnings: UserWarning: constrained_layout not applied") for line in out)
