"""The hull model's per-wall memo of its contact points (docking/contact/hull.py ``_contacts``)
gives exactly the computed points, and is not used for another pose or configuration."""

import math

import numpy as np
import pytest

from docking import closed_loop, scenario
from docking.contact.hull import _wall_frame


def _reference_contacts(model, quay, i, N, E, cp, sp):
    """The contact points as hull.py computed them before the memo (its loop, written out)."""
    pts, c, s = model._points(quay, i, N, E, cp, sp)
    a, b = quay.walls[i].extent
    out = []
    deepest = None
    h = quay.fender_projection
    for sj, pj, x, y in pts:
        if a <= sj <= b:
            if deepest is None or pj > deepest:
                deepest = pj
            if pj > h:
                out.append(("quay", pj - h, x, y))
    smin = min(q[0] for q in pts)
    smax = max(q[0] for q in pts)
    n = len(pts)
    for sf in model._fender_positions(quay, i, smin, smax):
        best = None
        for k in range(n):
            s1, p1, x1, y1 = pts[k]
            s2, p2, x2, y2 = pts[(k + 1) % n]
            if (s1 - sf) * (s2 - sf) > 0.0 or s1 == s2:
                continue
            f = (sf - s1) / (s2 - s1)
            pf = p1 + f * (p2 - p1)
            if best is None or pf > best[0]:
                best = (pf, x1 + f * (x2 - x1), y1 + f * (y2 - y1))
        if best is not None:
            out.append(("fender", best[0], best[1], best[2]))
    return out, c, s, deepest


@pytest.fixture(scope="module")
def hull():
    cfg = scenario.load("s1_unb1_noreset", {"quay.model": "hull"})
    loop = closed_loop.build(cfg)
    quay = loop.plant.quay
    berth = loop.physical["mission"]["berth"]
    return quay, quay.contact, (float(berth[0]), float(berth[1]), math.radians(berth[2]))


def _poses(berth, n=300, seed=3):
    rng = np.random.default_rng(seed)
    N0, E0, psi0 = berth
    for _ in range(n):
        # around the berth: clear, touching fenders, past the solid quay
        yield (N0 + float(rng.normal(0.0, 0.05)), E0 + float(rng.normal(0.0, 0.05)),
               psi0 + float(rng.normal(0.0, 0.05)))


def test_memo_is_the_computation(hull):
    quay, model, berth = hull
    assert isinstance(quay._hull_memo, list) and len(quay._hull_memo) == quay.n_walls
    touching = 0
    for N, E, psi in _poses(berth):
        cp, sp = math.cos(psi), math.sin(psi)
        for i in range(quay.n_walls):
            ref = _reference_contacts(model, quay, i, N, E, cp, sp)
            first = model._contacts(quay, i, N, E, cp, sp)         # computed, kept
            again = model._contacts(quay, i, N, E, cp, sp)         # the kept one
            assert again is first
            assert first == ref and model._contacts_at(quay, i, N, E, cp, sp) == ref
            touching += bool(ref[0])
    assert touching > 20                                           # the poses do reach the quay


def test_memo_not_used_for_another_pose_or_configuration(hull):
    quay, model, berth = hull
    N, E, psi = berth
    cp, sp = math.cos(psi), math.sin(psi)
    a = model._contacts(quay, 0, N, E, cp, sp)
    # one ulp further north: recomputed, not the kept result
    N1 = math.nextafter(N, math.inf)
    b = model._contacts(quay, 0, N1, E, cp, sp)
    assert b is not a and b == _reference_contacts(model, quay, 0, N1, E, cp, sp)
    # another wall at the same pose has its own entry
    if quay.n_walls > 1:
        c = model._contacts(quay, 1, N1, E, cp, sp)
        assert c == _reference_contacts(model, quay, 1, N1, E, cp, sp)
        assert model._contacts(quay, 0, N1, E, cp, sp) is b
    # another solid-quay line (a configuration change) is part of the key
    h0 = quay.fender_projection
    try:
        quay.fender_projection = 0.25 * h0
        d = model._contacts(quay, 0, N1, E, cp, sp)
        assert d is not b and d == _reference_contacts(model, quay, 0, N1, E, cp, sp)
    finally:
        quay.fender_projection = h0
    # configure starts afresh
    model._contacts(quay, 0, N, E, cp, sp)
    assert quay._hull_memo[0] is not None
    cfg = scenario.load("s1_unb1_noreset", {"quay.model": "hull"})
    fresh = closed_loop.build(cfg).plant.quay
    assert fresh._hull_memo == [None] * fresh.n_walls


def test_measure_with_memo(hull):
    quay, model, berth = hull
    for N, E, psi in _poses(berth, n=100, seed=5):
        cp, sp = math.cos(psi), math.sin(psi)
        for i in range(quay.n_walls):
            quay._hull_memo[i] = None
            m0 = model.measure(quay, i, N, E, cp, sp)
            m1 = model.measure(quay, i, N, E, cp, sp)
            ref = _reference_contacts(model, quay, i, N, E, cp, sp)[0]
            c, s_, p0, s0 = _wall_frame(quay, i, N, E, cp, sp)
            pmax = max(p0 + x * c + y * s_ for x, y in quay._hull_pts)
            want = pmax if pmax < -1e-3 * quay.L_ref else (max(d for _, d, _, _ in ref) if ref
                                                            else -1e-3 * quay.L_ref)
            assert m0 == m1 == want


def _quay(overrides):
    cfg = scenario.load("s1_unb1_noreset", {"quay.model": "hull", "quay.beta": [0.0], **overrides})
    quay = closed_loop.build(cfg).plant.quay
    return quay, quay.contact


def test_contacts_on_a_finite_wall(hull):
    # the hull hangs over the ends of an 8 m wall (vertices outside the segment); side-on poses
    # (the transom's two vertices at one s), and a vessel yawed across the wall
    quay, model = _quay({"quay.length": 8.0})
    rng = np.random.default_rng(11)
    n_partial = 0
    for k in range(400):
        N = 2.78 + float(rng.normal(0.0, 0.05))
        E = 5.0 + float(rng.uniform(-5.5, 5.5))
        psi = math.radians(90.0) if k % 4 == 0 else math.radians(90.0) + float(rng.normal(0.0, 0.6))
        cp, sp = math.cos(psi), math.sin(psi)
        ref = _reference_contacts(model, quay, 0, N, E, cp, sp)
        assert model._contacts_at(quay, 0, N, E, cp, sp) == ref
        pts = model._points(quay, 0, N, E, cp, sp)[0]
        n_partial += any(not -4.0 <= q[0] <= 4.0 for q in pts) and ref[3] is not None
    assert n_partial > 20


def test_contacts_with_fenders_at_vertices_and_near_zero():
    # listed fenders: three exactly at a vertex's along-wall position at the test pose, and
    # positions at and next to s = 0 (duplicated too), where the differences s - s_f get tiny
    quay0, model0 = _quay({})
    N, E, psi = 2.78, 5.0, math.radians(93.0)
    cp, sp = math.cos(psi), math.sin(psi)
    pts = model0._points(quay0, 0, N, E, cp, sp)[0]
    at_vertex = [pts[k][0] for k in (3, 10, 15)]
    fenders = at_vertex + [0.0, 1e-200, -1e-200, 5e-324, 0.5, 0.5]
    quay, model = _quay({"quay.fenders": fenders})
    assert sorted(quay._hull_fenders[0][1]) == sorted(fenders)
    rng = np.random.default_rng(2)
    poses = [(N, E, psi), (N, E - pts[7][0], psi)]       # vertex 7 at s = 0 exactly
    poses += [(N + float(rng.normal(0, 0.03)), E + float(rng.normal(0, 0.5)), psi + float(rng.normal(0, 0.3)))
              for _ in range(200)]
    hits = 0
    for N1, E1, psi1 in poses:
        cp1, sp1 = math.cos(psi1), math.sin(psi1)
        ref = _reference_contacts(model, quay, 0, N1, E1, cp1, sp1)
        assert model._contacts_at(quay, 0, N1, E1, cp1, sp1) == ref
        hits += sum(q[0] == "fender" for q in ref[0])
    assert hits > 200


def test_memo_keeps_the_last_poses(hull):
    from docking.contact.hull import MEMO_POSES
    quay, model, berth = hull
    N, E, psi = berth
    cp, sp = math.cos(psi), math.sin(psi)
    quay._hull_memo[0] = None
    Ns = [N + 1e-3 * k for k in range(MEMO_POSES + 1)]
    first = [model._contacts(quay, 0, Nk, E, cp, sp) for Nk in Ns[:MEMO_POSES]]
    # every one of the last MEMO_POSES poses is kept ...
    assert all(model._contacts(quay, 0, Nk, E, cp, sp) is r for Nk, r in zip(Ns, first))
    model._contacts(quay, 0, Ns[-1], E, cp, sp)
    # ... and the oldest is dropped for a new one
    again = model._contacts(quay, 0, Ns[0], E, cp, sp)
    assert again is not first[0] and again == first[0] == _reference_contacts(model, quay, 0, Ns[0], E, cp, sp)
    assert model._contacts(quay, 0, Ns[2], E, cp, sp) is first[2]


def test_contact_penetration_is_the_contact_search_deepest_vertex():
    # the reported penetration is the deepest in-segment vertex the contact search returns (kept or
    # not), and, with the hull beyond the wall's ends, minus its distance to the nearer end
    quay, model = _quay({"quay.length": 8.0})
    a, b = quay.walls[0].extent
    rng = np.random.default_rng(4)
    beyond = 0
    for k in range(300):
        N = 2.78 + float(rng.normal(0.0, 0.05))
        E = 5.0 + float(rng.uniform(-12.0, 12.0))
        psi = math.radians(90.0) + float(rng.normal(0.0, 0.6))
        cp, sp = math.cos(psi), math.sin(psi)
        deepest = _reference_contacts(model, quay, 0, N, E, cp, sp)[3]
        if deepest is None:
            pts = model._points(quay, 0, N, E, cp, sp)[0]
            want = -min(min(abs(q[0] - a), abs(q[0] - b)) for q in pts)
            assert want < 0.0
            beyond += 1
        else:
            want = deepest
        if k % 2:
            quay._hull_memo[0] = None                  # computed now, not kept from before
        else:
            model._contacts(quay, 0, N, E, cp, sp)      # kept
        assert model.contact_penetration(quay, 0, (N, E, psi), None) == want
    assert 20 < beyond < 280
