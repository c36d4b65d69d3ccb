"""hybrid.solve_ensemble against a Python loop of hybrid.solve over the same members.

Two systems: N bouncing balls (restitution in [0.5, 0.9], drop height in [0.5, 2] m, run to
their Zeno time), and N sampled-data loops (hybrid/examples/sampled_data.py, sample period
in [0.05, 0.2] s, 5 s). For each N the table gives the wall time of the ensemble and of the
loop measured in the same run (interleaved, best of ``--repeat``), the throughput of each in
member-jumps per second and members per second, the speed-up (loop time / ensemble time) and
the largest difference between the jump times of the two (the same members, so it shows
the ensemble computes the same thing).

    python benchmarks/bench_ensemble.py [--sizes 1,10,100,1000] [--repeat 3]
"""

import argparse
import time

import numpy as np

import hybrid
from hybrid.examples import bouncing_ball, sampled_data

G = bouncing_ball.GAMMA
A, B, K = 0.5, 1.0, 2.0          # the sampled-data example's defaults (hybrid/examples/sampled_data.py)


def balls_case(N, rng):
    lam = rng.uniform(0.5, 0.9, N)
    h0 = rng.uniform(0.5, 2.0, N)
    vs = hybrid.VectorizedSystem(
        lambda X, t, j, p: np.stack([X[:, 1], np.full(len(X), -G)], axis=1),
        lambda X, t, j, p: np.stack([np.zeros(len(X)), -p[:, 0] * X[:, 1]], axis=1),
        jump_guard=lambda X, t, j, p: np.maximum(X[:, 0], X[:, 1]),
        flow_guard=lambda X, t, j, p: -X[:, 0])
    X0 = np.c_[h0, np.zeros(N)]
    singles = [bouncing_ball.system(lam=v) for v in lam]
    return vs, X0, lam[:, None], singles, (0.0, 20.0)


def loops_case(N, rng):
    Ts = rng.uniform(0.05, 0.2, N)
    vs = hybrid.VectorizedSystem(
        lambda X, t, j, p: np.stack([A * X[:, 0] + B * X[:, 1], np.zeros(len(X)), np.ones(len(X))], axis=1),
        lambda X, t, j, p: np.stack([X[:, 0], -K * X[:, 0], np.zeros(len(X))], axis=1),
        jump_guard=lambda X, t, j, p: p[:, 0] - X[:, 2],
        flow_guard=lambda X, t, j, p: X[:, 2] - p[:, 0])
    X0 = np.tile(sampled_data.x0, (N, 1))
    singles = [sampled_data.system(A, B, K, T) for T in Ts]
    return vs, X0, Ts[:, None], singles, (0.0, 5.0)


def run(case, N, repeat, seed=0):
    vs, X0, P, singles, span = case(N, np.random.default_rng(seed))
    # warm up both paths (first calls pay for imports and numpy's caches)
    hybrid.solve_ensemble(vs, X0[:2], span, p=P[:2])
    hybrid.solve(singles[0], X0[0], span, dense_output=False)
    best_e = best_l = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        ens = hybrid.solve_ensemble(vs, X0, span, p=P)
        best_e = min(best_e, time.perf_counter() - t0)
        t0 = time.perf_counter()
        loop = [hybrid.solve(H, x0, span, dense_output=False) for H, x0 in zip(singles, X0)]
        best_l = min(best_l, time.perf_counter() - t0)
    jumps = sum(s.jump_count for s in ens)
    same = all(e.jump_count == s.jump_count and e.termination is s.termination for e, s in zip(ens, loop))
    dev = max(float(np.max(np.abs(e.jump_times - s.jump_times), initial=0.0)) if e.jump_count == s.jump_count
              else np.inf for e, s in zip(ens, loop))
    return best_e, best_l, jumps, same, dev


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1,10,100,1000", help="ensemble sizes N (comma-separated)")
    ap.add_argument("--repeat", type=int, default=3, help="best of this many interleaved runs (N < 1000; "
                    "N >= 1000 runs once)")
    a = ap.parse_args(argv)
    sizes = [int(s) for s in a.sizes.split(",")]
    print(f"{'system':<14}{'N':>6}{'jumps':>8}{'ensemble s':>12}{'loop s':>10}{'ens jumps/s':>13}"
          f"{'loop jumps/s':>14}{'ens members/s':>15}{'loop members/s':>16}{'ratio':>8}  same ends  max |dt_jump|")
    for name, case in (("bouncing ball", balls_case), ("sampled-data", loops_case)):
        for N in sizes:
            te, tl, jumps, same, dev = run(case, N, a.repeat if N < 1000 else 1)
            print(f"{name:<14}{N:>6}{jumps:>8}{te:>12.3f}{tl:>10.3f}{jumps / te:>13.0f}{jumps / tl:>14.0f}"
                  f"{N / te:>15.1f}{N / tl:>16.1f}{tl / te:>8.1f}  {str(same):<9}  {dev:.2e}")


if __name__ == "__main__":
    main()
