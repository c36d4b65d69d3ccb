"""Unberthing methods of the thesis controller as strategy objects (Steinsvik 2019, section 4.3).

The supervisor (:class:`docking.supervisor.DockingController`) runs DP, berthing and the quayside
mode the same way whatever the method; from departure on (``sup = 3``) it asks the scenario's
:class:`UnberthingMethod` (``unberthing.method``) for

* ``dp_active``: whether DP (on the reset reference) runs in the departure mode;
* :meth:`UnberthingMethod.force`: the commanded force when it does not;
* :meth:`UnberthingMethod.on_departure`: what to store at the departure jump;
* :meth:`UnberthingMethod.handover_guard`: the guard of the hand-over ``3 -> 4`` (``inf``: none);
* ``modes``: the names of the modes from departure on (plots, metrics, ``RunResult.modes``).

A new method is one file with a subclass and one ``docking.registry.UNBERTHING_METHODS.register``
call (or the entry-point group ``docking.unberthing_methods``).
"""

from __future__ import annotations

import math

from . import registry as _registry
from .controllers import berthing_force_ned, handover_guard, unberthing_force, wind_feedforward_ned

__all__ = ["UnberthingMethod", "UNB1", "UNB2", "get_method"]

#: Names of the modes before departure, common to every method (thesis Table 4.1).
COMMON_MODES = ("DP", "berthing")
#: The safe mode the supervisor aborts to (ours, issue 10): always the last mode.
ABORT_MODE = "abort"


class UnberthingMethod:
    """Base class: the hooks the supervisor calls from departure on (see the module docstring).

    Attributes
    ----------
    name : str
        The ``unberthing.method`` value.
    modes : tuple of str
        Mode names from departure on (``sup = 3, 4, ...``).
    dp_active : bool
        DP (on the reset reference) drives the vessel in the departure mode.
    handover : bool
        The method hands over to DP (``sup 3 -> 4``).
    """

    name = ""
    modes = ("unberthing",)
    dp_active = True
    handover = False

    def on_departure(self, ctrl, xl, frozen):
        """The frozen-force memory after the departure jump (NED; default: unchanged)."""
        return frozen

    def force(self, ctrl, xl, ul, dp):
        """Commanded body-frame force in the departure mode when ``dp_active`` is False."""
        return dp

    def handover_guard(self, ctrl, xl, ul):
        """Guard of the hand-over to DP; ``<= 0`` switches; ``inf``: never."""
        return math.inf

    def mode_names(self):
        """All the mode names of the thesis controller with this method, ``sup = 1, 2, ...``
        (the abort mode last)."""
        return COMMON_MODES + tuple(self.modes) + (ABORT_MODE,)

    def __repr__(self):
        return f"<unberthing method {self.name}>"


class _UNB1(UnberthingMethod):
    """UNB1 (4.7): DP on a reference model reset to a point off the quay (section 4.3)."""

    name = "UNB1"
    modes = ("UNB1",)
    dp_active = True


class _UNB2(UnberthingMethod):
    """UNB2 (4.8)-(4.10): the berthing force reversed (+ wind feed-forward), then a hand-over to DP."""

    name = "UNB2"
    modes = ("UNB2", "DP after hand-over")
    dp_active = False
    handover = True

    def on_departure(self, ctrl, xl, frozen):
        # tau_b at departure: frozen DP output + the bias at the bias clock (4.3), held in NED
        return berthing_force_ned(xl[ctrl.I_TB], frozen, ctrl.walls, ctrl.berthing)

    def force(self, ctrl, xl, ul, dp):
        psi = ul[2]
        wb = xl[ctrl.I_WB:ctrl.I_WB + 3]
        ffn = (0.0, 0.0, 0.0)
        if ctrl.ff.enabled:
            ffn = wind_feedforward_ned(ctrl.env_estimate(ul), wb)
        if ctrl.keep_compensation:
            # section 4.5: reverse the push of tau_b, keep the compensation of the load at berthing
            # (the DP output frozen at the switch holds -w_b): -(tau_b + w_b) - w_b
            ffn = (ffn[0] - 2.0 * wb[0], ffn[1] - 2.0 * wb[1], ffn[2])
        return unberthing_force(psi, xl[ctrl.I_F:ctrl.I_F + 3], ffn, yaw_moment=dp[2])

    def handover_guard(self, ctrl, xl, ul):
        return handover_guard(ul[0:3], ctrl.walls_at(ul[2]), ctrl.d_switch, ctrl.switch)


UNB1 = _UNB1()
UNB2 = _UNB2()

for _m in (UNB1, UNB2):
    _registry.UNBERTHING_METHODS.register(_m.name, _m)


def get_method(name):
    """The :class:`UnberthingMethod` named ``name`` (or ``name`` itself if it is one)."""
    if isinstance(name, UnberthingMethod):
        return name
    return _registry.UNBERTHING_METHODS.get(name)
