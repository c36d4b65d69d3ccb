"""Cost of the wind and observer functions that run in the ODE right-hand side.

Run: ``python benchmarks/bench_wind.py`` (from the repository root). Prints a
table of microseconds per call, best of several repeats of ``timeit``.
Budget (DESIGN): the whole plant flow map < 10 us, so wind speed and wind load
about 1-2 us each.
"""

from __future__ import annotations

import os
import sys
import timeit

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from docking.observer import ObserverParams, observer_derivative  # noqa: E402
from docking.wind import CS3_WINDAGE, Wind, WindParams, wind_load  # noqa: E402

M = np.array([[97.52, 0, 0], [0, 163.50, -12.68], [0, -12.68, 42.95]])
D = np.array([[6.909, 0, 0], [0, 22.83, -4.717], [0, -1.560, 23.09]])


def per_call_us(fn, number=100_000, repeat=7):
    """Best-of-``repeat`` time per call of ``fn()``, microseconds (loop overhead subtracted)."""
    best = min(timeit.repeat(fn, number=number, repeat=repeat)) / number
    empty = min(timeit.repeat(lambda: None, number=number, repeat=repeat)) / number
    return (best - empty) * 1e6


def main():
    const = Wind(WindParams(speed=2.7, direction_from=180.0, onset=180.0))
    gust = Wind(WindParams(speed=2.7, direction_from=180.0, onset=180.0, spectrum="norsok", seed=1))
    W = CS3_WINDAGE
    op = ObserverParams.for_vessel(M, D)
    ts = iter(np.linspace(200.0, 900.0, 10_000_000).tolist())  # varying t: no cache effects
    xh_list = (np.arange(15) * 0.01).tolist()
    xh_arr = np.arange(15) * 0.01
    y_list, y_arr = [0.1, 0.2, 0.3], np.array([0.1, 0.2, 0.3])
    tau = (1.0, 2.0, 0.5)

    def both(w):
        def f():
            V, b = w.speed_direction(next(ts))
            return wind_load(V, b, 1.2, 0.1, 0.05, W)
        return f

    rows = [
        ("speed_direction(t), constant wind", per_call_us(lambda: const.speed_direction(next(ts)))),
        ("speed_direction(t), NORSOK gusts", per_call_us(lambda: gust.speed_direction(next(ts)))),
        ("  iterator next(ts) alone", per_call_us(lambda: next(ts))),
        ("wind_load(V, beta, psi, u, v, windage)", per_call_us(lambda: wind_load(2.5, 0.1, 1.2, 0.1, 0.05, W))),
        ("speed_direction + wind_load, gusts", per_call_us(both(gust))),
        ("observer_derivative, list inputs", per_call_us(lambda: observer_derivative(xh_list, y_list, tau, op))),
        ("observer_derivative, ndarray inputs", per_call_us(lambda: observer_derivative(xh_arr, y_arr, tau, op))),
    ]
    w = max(len(r[0]) for r in rows)
    print(f"{'function':<{w}}  us/call")
    print("-" * (w + 9))
    for name, us in rows:
        print(f"{name:<{w}}  {us:7.3f}")
    print(f"\npython {sys.version.split()[0]}, numpy {np.__version__}; gust grid "
          f"{len(gust.u_grid)} samples, {len(gust.frequencies)} components; "
          "the speed_direction rows include the iterator")


if __name__ == "__main__":
    main()
