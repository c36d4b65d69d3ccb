import math

import pytest

from hybrid.sets import DEFAULT_TOL, Intersection, Sublevel, Superlevel, Union, as_set, everywhere, nowhere


def test_atom_and_superlevel():
    s = Sublevel(lambda x: x[0] - 1.0)
    assert s.contains([0.5]) and not s.contains([1.5])
    assert s.contains([1.0 + DEFAULT_TOL / 2])           # tolerance
    assert not s.contains([1.0 + DEFAULT_TOL / 2], tol=0.0)
    sup = Superlevel(lambda x: x[0] - 1.0)
    assert sup.contains([1.5]) and not sup.contains([0.5])


def test_constants_simplify():
    s = Sublevel(lambda x: x[0])
    assert (s & everywhere) is s and (s | nowhere) is s
    assert (s & nowhere) is nowhere and (s | everywhere) is everywhere
    assert ~everywhere is nowhere and ~nowhere is everywhere
    assert everywhere.value([0.0]) == -math.inf and nowhere.value([0.0]) == math.inf


def test_complement_is_closure_sharing_the_boundary():
    s = Sublevel(lambda x: x[0])
    assert s.contains([0.0], tol=0) and (~s).contains([0.0], tol=0)


def test_flattening_and_atoms_order():
    a, b, c = (Sublevel(lambda x, k=k: x[0] - k) for k in range(3))
    s = (a & b) & c
    assert isinstance(s, Intersection) and len(s.parts) == 3
    assert s.atoms() == (a, b, c)
    u = a | (b | c)
    assert isinstance(u, Union) and len(u.parts) == 3
    assert u.combine([5.0, -1.0, 2.0]) == -1.0 and s.combine([5.0, -1.0, 2.0]) == 5.0


def test_time_and_j_arguments():
    s = Sublevel(lambda x, t, j: t - j)
    assert s.contains([0.0], t=1.0, j=2) and not s.contains([0.0], t=3.0, j=2)


def test_as_set_refuses_plain_functions():
    with pytest.raises(TypeError, match="boolean indicator"):
        as_set(lambda x: True)
    assert as_set(True) is everywhere and as_set(None) is nowhere
    with pytest.raises(TypeError):
        as_set(3)
