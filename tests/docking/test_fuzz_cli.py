"""Fuzz the ``docking run`` contract (issue 11).

Hypothesis draws scenario keys and values from the schema (:mod:`docking.schema`): valid values,
values out of range, of the wrong type, non-finite and huge, unknown keys, odd strings, and
scenario files of malformed TOML, odd encodings and random bytes. Every case must end, within a
time bound, with exit 0 (it ran: the verdict is the first line of stdout), or 2 (refused: exactly
one line on stderr, ``docking: error: <key or file>: ...``, never an internal error), and never a
traceback. Seeded and bounded (``derandomize``), so CI runs the same cases every time.
"""

import contextlib
import io
import math
import os
import subprocess
import sys
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from docking import schema
from docking.cli import main

#: Examples per fuzz test; raise it for a longer exploration (``DOCKING_FUZZ_EXAMPLES=5000``).
N_EXAMPLES = int(os.environ.get("DOCKING_FUZZ_EXAMPLES", "500"))
#: Per-case bound, s: a short run (sim.t_end = 20 s, unless the case draws it) takes < 1 s.
CASE_SECONDS = 30.0
#: Every case starts from this (drawn keys come after, so they override it).
BASE = ["--set", "sim.t_end=20"]
KEYS = [k for k in schema.KEYS]
# valid draws that would only make a case slow, not different: kept short (their bound is tested
# in tests/docking/test_schema.py and measured, not fuzzed)
SLOW_VALID = {"sim.t_end": 60.0, "sim.max_step": None, "thrusters.time_constant": None, "sim.rtol": None,
              "sim.atol": None}


def _num_text(x):
    if isinstance(x, float) and math.isnan(x):
        return "nan"
    if isinstance(x, float) and math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(x)


def _valid_number(k):
    lo = k.lo if math.isfinite(k.lo) else -1e6
    hi = k.hi if math.isfinite(k.hi) else 1e6
    if k.name == "sim.t_end":
        hi = SLOW_VALID["sim.t_end"]
    if k.name in ("sim.max_step",):
        lo = 0.05
    if k.name == "thrusters.time_constant":
        lo = 0.1
    if k.name in ("sim.rtol", "sim.atol"):
        lo = 1e-8
    return st.floats(lo, hi, exclude_min=k.lo_open, exclude_max=k.hi_open, allow_nan=False)


def _bad_number(k):
    out = [st.sampled_from(["nan", "inf", "-inf", "1e308", "-1e308", "1e400", "9223372036854775807",
                            "-9223372036854775808", "0", "-0.0", "1e-300", "-1e-300"])]
    if math.isfinite(k.hi):
        out.append(st.floats(k.hi, k.hi * 10 + 10, exclude_min=True).map(_num_text))
    if math.isfinite(k.lo):
        out.append(st.floats(k.lo - abs(k.lo) * 10 - 10, k.lo, exclude_max=True).map(_num_text))
    return st.one_of(out)


def _wrong_type():
    return st.sampled_from(['"abc"', "true", "false", "[]", "[1, 2]", "[[1]]", "{a = 1}", '""', "none",
                            "[1, \"x\", 3]", "1979-05-27", "0x10", "[" + ",".join(["1"] * 2000) + "]"])


def _odd_text():
    return st.text(max_size=40)


def value_text(k, valid_only=False):
    """A ``--set`` value for key ``k``: valid, out of range, wrong type, non-finite, huge or odd."""
    num = _valid_number(k) if k.kind in ("float", "vector", "angles", "floats", "float_or_3", "points") else None
    valid = {
        "float": lambda: num.map(_num_text),
        "vector": lambda: st.lists(num, min_size=k.n, max_size=k.n).map(lambda v: "[" + ", ".join(map(_num_text, v)) + "]"),
        "angles": lambda: st.lists(st.floats(-360, 360), min_size=1, max_size=8).map(lambda v: "[" + ", ".join(map(_num_text, v)) + "]"),
        "floats": lambda: st.lists(num, min_size=1, max_size=min(k.n, 8)).map(lambda v: "[" + ", ".join(map(_num_text, v)) + "]"),
        "float_or_3": lambda: st.one_of(num.map(_num_text), st.lists(num, min_size=3, max_size=3).map(lambda v: "[" + ", ".join(map(_num_text, v)) + "]")),
        "bool": lambda: st.sampled_from(["true", "false"]),
        "int": lambda: st.integers(max(0, int(k.lo)), int(min(k.hi, 2**63 - 1))).map(str),
        "points": lambda: st.lists(st.lists(num, min_size=2, max_size=2), min_size=2, max_size=5).map(
            lambda ps: "[" + ", ".join("[" + ", ".join(map(_num_text, p)) + "]" for p in ps) + "]"),
        "str": lambda: st.text(max_size=20).map(lambda s: '"' + s.replace("\\", "").replace('"', "") + '"'),
        "choice": lambda: st.sampled_from(k.allowed_choices()),
        "controller": lambda: st.sampled_from(["thesis"]),
    }[k.kind]()
    if valid_only:
        return valid
    bad = [_wrong_type(), _odd_text()]
    if k.kind in ("float", "float_or_3"):
        bad.append(_bad_number(k))
    if k.kind in ("vector", "angles"):
        n = max(k.n, 1)
        bad.append(st.lists(_bad_number(k), min_size=n, max_size=n).map(lambda v: "[" + ", ".join(v) + "]"))
        bad.append(st.lists(st.floats(-1, 1), min_size=0, max_size=12).map(lambda v: "[" + ", ".join(map(_num_text, v)) + "]"))
    return st.one_of(valid, *bad)


pairs = st.sampled_from(KEYS).flatmap(lambda k: st.tuples(st.just(k.name), value_text(k)))
valid_pairs = st.sampled_from([k for k in KEYS if k.kind != "str"]).flatmap(
    lambda k: st.tuples(st.just(k.name), value_text(k, valid_only=True)))
unknown = st.tuples(st.text(min_size=0, max_size=20), st.text(max_size=10))
set_args = st.lists(st.one_of(pairs, pairs, pairs, unknown), min_size=1, max_size=3)


def run_case(argv):
    """Run ``docking`` in-process; return (code, stdout, stderr, seconds)."""
    out, err = io.StringIO(), io.StringIO()
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:                    # the contract: main returns, it does not exit
            code = ("SystemExit", exc.code)
    return code, out.getvalue(), err.getvalue(), time.perf_counter() - t0


def classify(code, out, err, seconds, check=False):
    """None if the case kept the contract, else the class of failure (a short string)."""
    if seconds > CASE_SECONDS:
        return "too slow"
    if "Traceback" in err or "Traceback" in out:
        return "traceback"
    if code == 2:
        lines = err.strip().splitlines()
        if len(lines) != 1:
            return "exit 2 without exactly one line"
        if not lines[0].startswith("docking: error: "):
            return "exit 2 without the error prefix"
        if "internal error" in lines[0]:
            return "internal error: " + lines[0].split(":", 4)[-2].strip()
        if len(lines[0]) > 700:
            return "message too long"
        return None
    if code == 0 or (check and code == 1):
        first = out.splitlines()[0] if out else ""
        if not (": SUCCESS" in first or ": FAILED" in first):
            return "ran without a verdict"
        if err.strip():
            return "stray stderr output"
        return None
    return f"exit code {code!r}"


@settings(max_examples=N_EXAMPLES, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(sets=set_args, check=st.booleans())
def test_fuzz_set_values_keep_the_contract(sets, check):
    argv = ["run", "s1_unb1_reset05", *BASE]
    for k, v in sets:
        argv += ["--set", f"{k}={v}"]
    if check:
        argv.append("--check")
    code, out, err, seconds = run_case(argv)
    assert classify(code, out, err, seconds, check) is None, (argv, code, out[-300:], err[-500:])


@settings(max_examples=max(N_EXAMPLES // 5, 20), deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(sets=st.lists(valid_pairs, min_size=1, max_size=4))
def test_fuzz_valid_values_run_or_are_refused_by_a_cross_check(sets):
    argv = ["run", "s1_unb1_reset05", *BASE, "--check"]
    for k, v in sets:
        argv += ["--set", f"{k}={v}"]
    code, out, err, seconds = run_case(argv)
    assert classify(code, out, err, seconds, check=True) is None, (argv, code, out[-300:], err[-500:])
    if code == 2:          # a valid value may be refused only by a check across keys, never its own range
        assert refusal_of_a_valid_value(err, [k for k, _ in sets]) is None, (argv, err)


#: Keys whose range depends on other keys (a drawn value may be valid alone and refused together).
CROSS = {"scale", "wind.speed", "current.speed", "sim.t_end", "sim.max_step", "wind.f_max", "quay.stiffness",
         "quay.damping", "start.pose", "quay.beta", "quay.position", "vessel.preset", "unberthing.adaptive_reset",
         "mission.berth", "mission.final", "quay.length", "quay.fenders", "ferry.approach_speed",
         "ferry.speed_limit", "ferry.slowdown_distance", "ferry.handover_radius",
         "ferry.berth_a", "ferry.berth_b"}     # as mission.berth: the heading's own +-360 deg range


def refusal_of_a_valid_value(err, keys):
    """The class of failure when an exit-2 line refuses a drawn valid value by its own range, else None."""
    line = err.strip()
    for k in keys:
        if k in CROSS:
            continue
        if line.startswith((f"docking: error: {k}: ", f"docking: error: {k}[")):
            return f"valid value of {k} refused: {line[:120]}"
    if "<= 0.2/dt" in line or "internal" in line:
        return f"refused by a model, not the schema: {line[:120]}"
    return None


toml_text = st.one_of(
    st.binary(max_size=200),
    st.text(max_size=200).map(lambda s: s.encode("utf-8", "surrogatepass") if False else s.encode("utf-8", "replace")),
    st.text(max_size=100).map(lambda s: s.encode("utf-16")),
    st.text(alphabet=st.characters(min_codepoint=0xA0, max_codepoint=0xFF), min_size=1, max_size=50).map(
        lambda s: f'description = "{s}"\n'.encode("latin-1")),
    st.lists(pairs, min_size=1, max_size=4).map(
        lambda ps: "\n".join(f'"{k}" = {v}' for k, v in ps).encode("utf-8", "replace")),
    st.lists(pairs, min_size=1, max_size=3).map(
        lambda ps: "\n".join(f"[{k.rsplit('.', 1)[0]}]\n{k.rsplit('.', 1)[-1]} = {v}" if "." in k else f"{k} = {v}"
                             for k, v in ps).encode("utf-8", "replace")),
)


@settings(max_examples=max(N_EXAMPLES // 3, 20), deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(data=toml_text)
def test_fuzz_scenario_files_keep_the_contract(data, tmp_path):
    f = tmp_path / "fuzz.toml"
    f.write_bytes(data)
    code, out, err, seconds = run_case(["run", str(f), *BASE])
    assert classify(code, out, err, seconds) is None, (data[:200], code, out[-300:], err[-500:])


@pytest.mark.parametrize("argv", [
    ["run", "s1_unb1_reset05", "--set", "sim.t_end=20", "--set", "wind.speed=1e308"],
    ["run", "s1_unb1_reset05", "--set", "sim.t_end=20", "--set", "quay.beta=[0, 180]"],
    ["run", "s1_unb1_reset05", "--set", "sim.t_end=20", "--set", "start.velocity=[\"\x01\", 2, 3]"],
    ["run", "s1_unb1_reset05", "--set", "sim.t_end=20", "--set", "wind.direction_from=\U0001F600"],
])
def test_contract_in_a_real_process(argv):
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "docking", *argv], capture_output=True, text=True, timeout=120)
    assert classify(p.returncode, p.stdout, p.stderr, time.perf_counter() - t0 - 5.0) is None, p.stderr
