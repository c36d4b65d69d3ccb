"""hybrid: hybrid dynamical systems in the Goebel-Sanfelice-Teel framework, on scipy.

    x' = f(x)  for x in C,        x+ = g(x)  for x in D

>>> import numpy as np, hybrid
>>> from hybrid.sets import Sublevel
>>> H = hybrid.HybridSystem(lambda x: np.array([1.0]), lambda x: np.array([0.0]),
...                         flow_set=Sublevel(lambda x: x[0] - 1.0),
...                         jump_set=Sublevel(lambda x: 1.0 - x[0]))
>>> sol = hybrid.solve(H, [0.0], (0.0, 3.5))
>>> [round(float(t), 12) for t in sol.jump_times]
[1.0, 2.0, 3.0]
"""

from . import composite, sets, testing
from .sets import Sublevel, Superlevel, everywhere, nowhere
from .solution import FlowSegment, HybridSolution, TerminationCause
from .solver import METHODS, PRIORITIES, Priority, solve
from .system import HybridSystem, check_functions
from .ensemble import VectorizedSystem, solve_ensemble

__all__ = [
    "HybridSystem", "HybridSolution", "FlowSegment", "TerminationCause", "solve",
    "METHODS", "PRIORITIES", "Priority", "check_functions", "sets", "Sublevel", "Superlevel", "everywhere", "nowhere", "composite", "testing",
    "VectorizedSystem", "solve_ensemble",
]
# hybrid.symbolic (sympy) and hybrid.plotting (matplotlib) are imported on demand: import hybrid.symbolic
__version__ = "0.1.0"
