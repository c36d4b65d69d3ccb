"""hybrid.solution.FlowSegment: the one-time path of ``seg(t)`` gives exactly the general path's floats.

A Python float or int inside the interval of a segment whose dense output is an ascending
scipy OdeSolution goes straight to the step's interpolant; everything else (arrays, times
outside or on a zero bound, segments without dense output or with another dense output) takes
the general path, unchanged. The general path of a single time is reached with a 0-d array.
"""

import copy
import pickle

import numpy as np
import pytest
from scipy.integrate import RK45, OdeSolution

from hybrid import FlowSegment, HybridSystem, solve
from hybrid.sets import Sublevel, Superlevel


def _bits(a):
    a = np.asarray(a)
    return a.dtype, a.shape, a.tobytes()


def _same(seg, tt):
    """seg(tt) by the one-time path (float and, where whole, int) equals the general path, bit for bit."""
    ref = seg(np.asarray(tt, dtype=float))                   # 0-d array: the general path
    assert _bits(seg(float(tt))) == _bits(ref)
    assert _bits(seg(np.float64(tt))) == _bits(ref)
    if float(tt).is_integer():
        assert _bits(seg(int(tt))) == _bits(ref)
    return ref


def _oscillator():
    """Three coupled states with many steps per flow and a jump every 1.5 time units (t in [1, 7])."""
    return HybridSystem(lambda x: np.array([x[1], -x[0] - 0.1 * x[1], 1.0]),
                        lambda x: np.array([x[0], -x[1], 0.0]),
                        flow_set=Sublevel(lambda x: x[2] - 1.5), jump_set=Superlevel(lambda x: x[2] - 1.5))


@pytest.fixture(scope="module", params=["RK45", "RK23", "DOP853", "Radau"])
def flows(request):
    sol = solve(_oscillator(), [1.0, 0.0, 0.0], (1.0, 7.0), method=request.param, rtol=1e-8, atol=1e-10,
                max_step=0.3)
    segs = [s for s in sol.segments if s.dense is not None and s.t.size >= 3]
    assert len(segs) >= 3
    return segs


def test_one_time_path_is_the_general_path(flows):
    n = 0
    for seg in flows:
        assert seg._steps is not None
        ts = np.asarray(seg.t)
        mids = 0.5 * (ts[:-1] + ts[1:])
        # every step time (the ends included), midpoints, and the neighbours of each step time inside
        for tt in np.concatenate([ts, mids, np.nextafter(ts, np.inf)[:-1], np.nextafter(ts, -np.inf)[1:]]):
            ref = _same(seg, tt)
            assert ref.shape == (3,)
            n += 1
        _same(seg, 2.0 if seg.t_start <= 2.0 <= seg.t_end else seg.t_start)      # an int time
        # the ends give the samples the solver stored (the interpolant at its own end points)
        assert np.allclose(seg(seg.t_start), seg.x[0], rtol=0, atol=1e-12)
        assert np.allclose(seg(seg.t_end), seg.x[-1], rtol=0, atol=1e-9)
    assert n > 60


@pytest.mark.parametrize("method", ["RK45", "RK23"])
def test_one_time_path_is_the_general_path_on_a_larger_system(method):
    """Past the solver's small-system size (its own evaluator then differs), 30 states: the one-time
    path's direct polynomial (hybrid.solution._poly_evaluator) gives the interpolant's floats."""
    n = 30
    A = -0.05 * np.eye(n) + 0.3 * (np.eye(n, k=1) - np.eye(n, k=-1))
    A[0, :] = 0.0
    b = np.zeros(n)
    b[0] = 1.0
    H = HybridSystem(lambda x: A @ x + b, lambda x: np.concatenate([[0.0], -x[1:]]),
                     jump_set=Superlevel(lambda x: x[0] - 1.3))
    sol = solve(H, np.linspace(1.0, -1.0, n) * np.r_[0.0, np.ones(n - 1)], (0.0, 6.0), method=method,
                rtol=1e-7, atol=1e-9, max_step=0.2)
    segs = [s for s in sol.segments if s.dense is not None and s.t.size >= 3]
    assert len(segs) >= 3 and sol.jump_count >= 3
    k = 0
    for seg in segs:
        ts = np.asarray(seg.t)
        for tt in np.concatenate([ts, 0.5 * (ts[:-1] + ts[1:]), 0.3 * ts[:-1] + 0.7 * ts[1:]]):
            assert _same(seg, tt).shape == (n,)
            k += 1
    assert k > 60


def test_one_time_path_skips_the_general_call(flows):
    seg = flows[0]
    d = seg.dense
    tt = float(0.5 * (seg.t[1] + seg.t[2]))
    ref = seg(np.asarray(tt))
    fresh = FlowSegment(seg.j, seg.t, seg.x, OdeSolution(d.ts, d.interpolants))

    def refuse(t):
        raise AssertionError("the general path was taken")
    fresh.dense._call_single = refuse                        # what OdeSolution.__call__ uses for one time
    assert _bits(fresh(tt)) == _bits(ref)
    with pytest.raises(AssertionError, match="general path"):
        fresh(np.asarray(tt))
    with pytest.raises(AssertionError, match="general path"):
        fresh(np.float32(tt))                                 # not a Python float: the general path


def test_outside_and_near_the_ends_as_before(flows):
    seg = flows[1]
    lo, hi = seg.t_start, seg.t_end
    for tt in (lo - 1e-13 * max(abs(lo), 1.0), hi + 1e-13 * max(abs(hi), 1.0)):
        # within the general path's tolerance: clipped to the end, for a float as for an array
        assert _bits(seg(tt)) == _bits(seg(np.asarray(tt))) == _bits(seg(min(max(tt, lo), hi)))
    for tt in (lo - 1.0, hi + 1.0, hi + 1e-6):
        with pytest.raises(ValueError, match="outside the flow interval"):
            seg(tt)
        with pytest.raises(ValueError, match="outside the flow interval"):
            seg(np.asarray([lo, tt]))
    # nan is not inside: the general path decides (as before)
    assert _bits(seg(float("nan"))) == _bits(seg(np.asarray(float("nan"))))


def test_arrays_are_the_dense_output(flows):
    seg = flows[0]
    tt = np.linspace(seg.t_start, seg.t_end, 11)
    out = seg(tt)
    assert out.shape == (11, 3)
    assert _bits(out) == _bits(seg.dense(tt).T)
    assert _bits(out[4]) == _bits(seg(float(tt[4])))
    assert _bits(seg(list(tt))) == _bits(out)                # a list is an array too


def test_zero_bound_takes_the_general_path():
    sol = solve(_oscillator(), [1.0, 0.0, 0.0], (0.0, 1.0), rtol=1e-8, atol=1e-10)
    seg = sol.segments[0]
    assert seg.t_start == 0.0 and seg._steps is not None
    for tt in (0.0, -0.0, 0, 1e-300, float(seg.t[1])):
        assert _bits(seg(tt)) == _bits(seg(np.asarray(tt, dtype=float)))


def test_segments_without_the_path_are_unchanged(flows):
    seg = flows[0]
    tt = float(0.5 * (seg.t[1] + seg.t[2]))
    # no dense output: linear interpolation of the samples
    bare = FlowSegment(seg.j, seg.t, seg.x, None)
    assert bare._steps is None
    lin = np.array([np.interp(tt, seg.t, seg.x[:, k]) for k in range(3)])
    assert _bits(bare(tt)) == _bits(lin) == _bits(bare(np.asarray(tt)))
    # another dense output: called as it is
    odd = FlowSegment(seg.j, seg.t, seg.x, lambda t: seg.dense(t) + 1.0)
    assert odd._steps is None
    assert _bits(odd(tt)) == _bits(seg(tt) + 1.0)
    # a descending OdeSolution, or one that picks the upper step at a step time (alt_segment)
    d = seg.dense
    if hasattr(d, "side"):                                    # scipy >= 1.12 has alt_segment
        alt = FlowSegment(seg.j, seg.t, seg.x, OdeSolution(d.ts, d.interpolants, alt_segment=True))
        assert alt._steps is None
        t1 = float(seg.t[1])                                  # a step time: alt picks the step after it
        assert _bits(alt(t1)) == _bits(d.interpolants[1](t1)) == _bits(alt(np.asarray(t1)))
    down = OdeSolution(d.ts[::-1], d.interpolants[::-1])
    assert FlowSegment(seg.j, seg.t, seg.x, down)._steps is None


def test_one_sample_and_zero_length_segments():
    x = np.array([[1.0, -2.0, 0.5]])
    one = FlowSegment(3, np.array([2.0]), x, None)
    for tt in (2.0, 2, np.float64(2.0)):
        out = one(tt)
        assert out.shape == (3,) and _bits(out) == _bits(x[0])
        assert out is not x[0] and not np.shares_memory(out, x)
    assert one(np.array([2.0, 2.0])).shape == (2, 3)
    with pytest.raises(ValueError, match="outside the flow interval"):
        one(2.5)
    # a zero-length flow with an interpolant (OdeSolution accepts ts = [t, t])
    solver = RK45(lambda t, y: -y, 2.0, np.array([1.0, 2.0]), 3.0)
    solver.step()
    interp = solver.dense_output()
    seg = FlowSegment(0, np.array([2.0, 2.0]), np.array([[1.0, 2.0], [1.0, 2.0]]),
                      OdeSolution(np.array([2.0, 2.0]), [interp]))
    assert seg._steps is not None
    assert _bits(seg(2.0)) == _bits(seg(np.asarray(2.0))) == _bits(interp(2.0))


def test_pickles_and_copies_leave_the_table_out(flows):
    seg = flows[0]
    tt = float(seg.t[1])
    ref = seg(tt)
    assert "_steps" in seg.__dict__                          # built by the call
    for other in (pickle.loads(pickle.dumps(seg)), copy.copy(seg), copy.deepcopy(seg)):
        assert "_steps" not in other.__dict__
        assert _bits(other(tt)) == _bits(ref)
        assert other.j == seg.j and np.array_equal(other.t, seg.t)
