"""Fake run functions with the signature of docking.api.run_json, for campaign tests and benchmarks.

Top-level functions of an importable module, so process pools and Dask can send them by
reference. Each call appends one line ``<pid> <json overrides>`` to the file named by the
environment variable ``CAMPAIGN_FAKE_LOG`` (if set): tests count the calls made in worker
processes that way.
"""

import json
import math
import os
import time

LOG_ENV = "CAMPAIGN_FAKE_LOG"


def _log(overrides):
    path = os.environ.get(LOG_ENV)
    if path:
        line = f"{os.getpid()} {json.dumps(overrides, sort_keys=True)}\n"
        fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)   # one write: atomic append
        try:
            os.write(fd, line.encode())
        finally:
            os.close(fd)


def logged_calls(path, with_pid=False):
    """The overrides of every logged call, as a list of dicts (``with_pid``: ``(pid, dict)`` pairs)."""
    if not os.path.exists(path):
        return []
    with open(path) as f:
        calls = [line.split(" ", 1) for line in f if line.strip()]
    return [(int(pid), json.loads(ov)) if with_pid else json.loads(ov) for pid, ov in calls]


def _result(scenario, overrides):
    speed = float(overrides.get("wind.speed", 0.0))
    direction = float(overrides.get("wind.direction_from", 180.0))
    seed = int(overrides.get("wind.seed", 0))
    impact = 0.01 * speed * (1.0 + math.cos(math.radians(direction))) + 1e-6 * (seed % 1000)
    clear = 20.0 + 5.0 * speed if overrides.get("unberthing.method", "UNB2") == "UNB2" else None
    success = speed < 3.0
    return {
        "scenario": str(scenario),
        "success": success,
        "termination": "T_END",
        "modes": [{"sup": 1, "t": 0.0}, {"sup": 2, "t": 120.0 + speed}],
        "jumps": 1,
        "metrics": {"impact_speed": impact, "clear_time": clear, "berthing_time": 120.0 + speed,
                    "max_thrust_utilisation": min(1.0, speed / 4.0)},
        "wall_time_s": 0.0,
        "config": {"overrides": dict(overrides)},
        "failure": None if success else "max_bounce",
    }


def fake_run(scenario, overrides):
    """Deterministic: metrics are closed-form functions of the overrides; fails for wind.speed >= 3."""
    _log(overrides)
    return _result(scenario, overrides)


def raising_run(scenario, overrides):
    """Like fake_run, but raises ValueError for wind.speed == 2 (and ZeroDivisionError for 0)."""
    _log(overrides)
    speed = float(overrides.get("wind.speed", 1.0))
    if speed == 2.0:
        raise ValueError(f"bad wind speed {speed}")
    if speed == 0.0:
        return 1 / 0
    return _result(scenario, overrides)


def numeric_run(scenario, overrides):
    """A numerical failure: for wind.speed > 5 the run 'blows up' (success False, NaN metric)."""
    _log(overrides)
    res = _result(scenario, overrides)
    if float(overrides.get("wind.speed", 0.0)) > 5.0:
        res.update(success=False, termination="BLOWUP", failure="BLOWUP: state not finite at t = 12.5 s")
        res["metrics"]["impact_speed"] = float("nan")
    return res


def sleepy_run(scenario, overrides):
    """fake_run after sleeping ``fake.sleep`` seconds (default 0.05): slow enough to interrupt."""
    _log(overrides)
    time.sleep(float(overrides.get("fake.sleep", 0.05)))
    return _result(scenario, overrides)


def busy_run(scenario, overrides):
    """fake_run after ``fake.cost_s`` seconds (default 0.02) of pure-Python CPU work."""
    t_end = time.perf_counter() + float(overrides.get("fake.cost_s", 0.02))
    x = 0
    while time.perf_counter() < t_end:
        for i in range(200):
            x += i * i
    return _result(scenario, overrides)


def dying_run(scenario, overrides):
    """fake_run, except that a point with ``fake.die`` true kills its worker process (``os._exit``)."""
    _log(overrides)
    if overrides.get("fake.die"):
        os._exit(3)
    return _result(scenario, overrides)
