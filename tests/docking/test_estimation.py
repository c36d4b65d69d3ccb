"""The controller on the passive observer's estimates (control.observer = true)."""

import numpy as np

from docking.api import run
from tests.internal.runs import case


def test_docking_on_estimates_berths_like_on_true_states():
    res = run("s1_unb1_reset05", {"control.observer": "true", "sim.t_end": 150.0})
    loop, sol = res.loop, res.solution
    names = loop.state_names
    assert {"sensor.meas_tau", "observer.N_hat"} <= set(names)
    # the sensor samples at 10 Hz: about 1,500 timer jumps in 150 s, each at a multiple of T_s
    k = sol.x[-1, names.index("sensor.meas_k")]
    assert 1490 <= k <= 1502
    # the estimates follow the truth to a fraction of the 2 cm measurement noise
    X = sol.x[len(sol.t) // 2:]
    err_n = X[:, names.index("observer.N_hat")] - X[:, names.index("plant.N")]
    err_e = X[:, names.index("observer.E_hat")] - X[:, names.index("plant.E")]
    assert np.sqrt(np.mean(err_n ** 2)) < 0.01 and np.sqrt(np.mean(err_e ** 2)) < 0.01
    # and the docking on estimates berths within a second or two of the ideal-state run
    ideal = case("s1_unb1_reset05")
    assert abs(res.metrics["berthing_time"] - ideal.metrics["berthing_time"]) < 2.0


def test_docking_on_estimates_runs_past_the_corner_contact():
    # the 10 Hz sensor makes every flow between contact events 0.1 s long; the corner contact at
    # about 205 s is a pair of jumps at one instant (wall 1 arrives, wall 0 released), which the
    # solver's Zeno rule took for an accumulation after ten equal flows (ZENO at t = 205.1 s)
    res = run("s2_unb2_sw1_ff", {"control.observer": "true"})
    assert str(res.solution.termination) == "T_END", res.solution.message
    assert res.success, res.failure
