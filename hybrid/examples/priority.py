"""HyEQ Toolbox Example 1.8, "choosing behaviour in C ∩ D".

    f(x) = -x on C = [0, 1],    g(x) = 1 + mod(x, 2) on D = {1} ∪ {2}

From x0 = 1 (in C ∩ D):

* jump priority: jumps forever between 1 and 2 at t = 0 (x = 1, 2, 1, 2, ...);
* flow priority: flows x(t) = exp(-t) and never jumps (D is not reached again);
* random priority: at x = 1 each decision is a fair coin; after a jump to 2
  (not in C) the next jump is forced; once it flows it decays like exp(-(t - t_j)).

The points of D are sets ``{|x - 1| <= 0}``: guards that touch zero without
changing sign, which the solver treats as members (membership is ``<= tol``).
"""

import numpy as np

from ..sets import Sublevel
from ..system import HybridSystem


def system():
    return HybridSystem(
        lambda x: -x,
        lambda x: 1.0 + np.mod(x, 2.0),
        flow_set=Sublevel(lambda x: -x[0], "x>=0") & Sublevel(lambda x: x[0] - 1.0, "x<=1"),
        jump_set=Sublevel(lambda x: abs(x[0] - 1.0), "x=1") | Sublevel(lambda x: abs(x[0] - 2.0), "x=2"),
        state_names=("x",), name="HyEQ example 1.8")


x0 = np.array([1.0])
t_span = (0.0, 5.0)
