"""The benchmarks' ``--against`` modes run (their numbers are not tested: timings live in benchmarks/)."""

import os
import subprocess
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


def _run(*args):
    return subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=300)


def test_bench_docking_against_a_checkout_prints_both_and_their_ratio():
    # this checkout against itself: the child script uses only names every version has had
    r = _run("benchmarks/bench_docking.py", "--against", ROOT, "--pairs", "1")
    assert r.returncode == 0, r.stderr[-500:]
    lines = r.stdout.splitlines()
    assert lines[1].lstrip().startswith("this checkout :") and "ratio (best / best):" in lines[-1]
    ratio = float(lines[-1].split(":")[1].split()[0])
    assert 0.2 < ratio < 5.0


def test_the_against_modes_refuse_a_folder_that_is_no_checkout(tmp_path):
    for script in ("benchmarks/bench_docking.py", "benchmarks/bench_envelope.py"):
        r = _run(script, "--against", str(tmp_path))
        assert r.returncode != 0 and "--against must be a checkout holding docking/" in r.stderr
