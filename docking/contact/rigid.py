"""Rigid impact with restitution, resting contact and Coulomb friction.

An impact is a jump of the velocity by an impulse along G through the contact point,
``nu+ = nu - (1 + e) w / (G . M^-1 G) M^-1 G`` so that ``w+ = -e w``. If ``e w < rest_speed``
the impact is plastic (``w+ = 0``) and, if the net force pushes into the wall, the wall goes to
resting contact (mode 1), left when its multiplier crosses 0: the bounce sequence ends after
finitely many jumps instead of being Zeno. Friction (coefficient ``friction``) acts along the
wall in resting contact (see :mod:`docking.quay`).

In a corner the plastic arrival at one wall may throw the vessel off the other, resting one (their
normals are coupled through M^-1), and the two walls take turns: the corner rule
(:meth:`docking.contact.ImpactContact.rest_in_corner`, ``quay.corner_hold``) holds both walls at
once where the coupling is strong enough, as the step model does (docking/contact/step.py).
"""

from __future__ import annotations

import numpy as np

from .. import registry as _registry
from ..errors import check_nonnegative, check_positive, check_range
from . import CONSTRAINED, ImpactContact

__all__ = ["RigidContact", "RIGID"]


class RigidContact(ImpactContact):
    """Impulse ``w+ = -e w`` at the wall; resting contact (mode 1) below ``rest_speed``."""

    name = "rigid"
    keys = ("restitution", "friction", "corner_hold")
    description = "rigid impact: restitution e, Coulomb friction mu in resting contact"
    constrained_mode = 1.0
    #: a free wall's transition (arrive) does not read its multiplier
    multiplier_free_modes = (0.0,)

    def configure(self, quay, thrusters, options):
        vref = quay.v_ref
        quay.restitution = check_range("quay.restitution", options.get("restitution", 0.5), 0.0, 1.0)
        s = options.get("rest_speed")
        quay.rest_speed = check_nonnegative("quay.rest_speed", 1e-3 * vref if s is None else s, "m/s")
        quay.friction = check_nonnegative("quay.friction", options.get("friction", 0.0))
        s = options.get("friction_speed")
        quay.friction_speed = check_positive("quay.friction_speed", 1e-4 * vref if s is None else s, "m/s")
        self.configure_corner(quay, options)

    def wall_flow(self, quay, i, z, N, E, cp, sp, u, v, r, zdot):
        return None if z[4 * i] < 0.5 else CONSTRAINED

    def transitions(self, quay, i, mode, z, p, lam_i, out):
        if mode < 0.5:
            out.append(((p - z[4 * i + 3]) / quay.L_ref - quay.hysteresis, i, "arrive"))
        else:
            out.append((-lam_i / quay.F_ref, i, "release"))

    def tiny(self, quay):
        return quay.rest_speed

    def arrival(self, quay, kind, i, eta, nu, z, tau_ext, p, w):
        b = 4 * i
        z[b + 1] = w
        e = quay.restitution
        if w > 0.0 and e * w >= quay.rest_speed and e > 0.0:
            held = [k for k in range(quay.n_walls) if k != i and z[4 * k] > 0.5]
            ws = [i] + held
            nu_p, Lam = quay.impulse(eta, nu, ws, [-e * w] + [0.0] * len(held))
            if len(held) and np.any(Lam[1:] < 0):
                keep = [i] + [k for k, L in zip(held, Lam[1:]) if L >= 0]
                for k, L in zip(held, Lam[1:]):
                    if L < 0:
                        z[4 * k] = 0.0
                nu_p, Lam = quay.impulse(eta, nu, keep, [-e * w] + [0.0] * (len(keep) - 1))
            z[b + 2] += quay.kinetic_energy(nu) - quay.kinetic_energy(nu_p)
            return tuple(nu_p.tolist()), z
        nu_p, z2, lam_i = quay.project_into(eta, nu, z, tau_ext, i, 1.0)
        z2[b + 2] += quay.kinetic_energy(nu) - quay.kinetic_energy(nu_p)
        if lam_i < 0.0:
            z2[b] = 0.0  # plastic impact, but the net force already pulls it away
            z2[b + 3] = max(p, 0.0)
        return tuple(nu_p.tolist()), z2


RIGID = _registry.CONTACT_MODELS.register("rigid", RigidContact())
