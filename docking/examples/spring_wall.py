"""A contact model in one file: a one-sided linear spring-damper wall, written with public names.

While the vessel is past a wall (penetration ``p > 0``) the wall pushes back with
``F = max(0, k p + c w)`` along its normal (``w`` the normal speed into it; a wall never pulls),
and the damping's power ``c w^2`` is booked as dissipated energy. Each wall has two modes: 0 free,
1 in contact; ``transitions`` says when to switch and ``apply`` switches. Used by
``docs/own-controller.md`` (*Your own contact model*) and importable by worker processes as
``quay.model = "docking.examples.spring_wall:SPRING_WALL"``.
"""

import math

from docking import registry
from docking.contact import ContactModel

#: Natural frequency of the vessel on the spring, sqrt(k / m22) [rad/s], when quay.stiffness is
#: not given. Assumed: ten times faster than the vessel's motions, slower than the solver's steps.
OMEGA = 10.0
#: Damping ratio of the wall when quay.damping is not given (assumed: a well-damped fender).
ZETA = 0.5
#: Hysteresis of the separation, a fraction of L_pp: the contact ends 1e-6 L_pp out, not at p = 0
#: exactly, or a vessel resting on the wall would switch modes at every step (a ZENO run).
HYSTERESIS = 1e-6


class SpringWall(ContactModel):
    """One-sided linear spring-damper at every wall (``quay.stiffness`` N/m, ``quay.damping`` N s/m)."""

    name = "spring_wall"
    keys = ("stiffness", "damping")                 # the [quay] keys this model reads
    description = "one-sided linear spring-damper (docking/examples/spring_wall.py)"
    multiplier_free_modes = (0.0, 1.0)              # no transition reads a constraint multiplier

    def configure(self, quay, thrusters, options):
        m22 = float(quay.vessel.M[1, 1])            # sway mass with added mass, kg
        k = options.get("stiffness")
        quay.k_wall = OMEGA ** 2 * m22 if k is None else float(k)
        c = options.get("damping")
        quay.c_wall = 2.0 * ZETA * math.sqrt(quay.k_wall * m22) if c is None else float(c)

    def wall_flow(self, quay, i, z, N, E, cp, sp, u, v, r, zdot):
        if z[4 * i] < 0.5:                          # slot 4i: the wall's mode (0 free, 1 contact)
            return None
        c, s, g3, p, w = quay.geometry(N, E, cp, sp, u, v, r, i)
        F = max(0.0, quay.k_wall * p + quay.c_wall * w)
        if F > 0.0:
            zdot[4 * i + 2] = quay.c_wall * w * w   # slot 4i+2: energy dissipated in this wall, J
        return c, s, g3, F                          # a force F along the normal G = (c, s, g3)

    def transitions(self, quay, i, mode, z, p, lam_i, out):
        # each due when its value crosses 0 upwards; values are scaled (by L_pp here)
        if mode < 0.5:
            out.append((p / quay.L_ref, i, "arrive"))
        else:
            out.append((-p / quay.L_ref - HYSTERESIS, i, "leave"))

    def apply(self, quay, kind, i, eta, nu, z, tau_ext, p, w):
        if kind == "arrive":
            z[4 * i] = 1.0
            z[4 * i + 1] = w                        # slot 4i+1: the impact speed, read by the metrics
        else:
            z[4 * i] = 0.0
        return nu, z                                # a spring takes no impulse: the velocity is kept

    def stored_energy(self, quay, mode, p, z_face):
        return 0.5 * quay.k_wall * p * p if mode > 0.5 and p > 0.0 else 0.0


SPRING_WALL = registry.CONTACT_MODELS.register("spring_wall", SpringWall())
