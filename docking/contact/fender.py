"""A one-sided massless spring-damper fender at the wall line.

Force ``F = F_s(delta) + c w`` with deflection delta = p, ``F_s = k delta`` (or a rated
reaction-deflection ``curve``). Contact begins when p reaches the fender face y and ends when F
falls to 0 (a fender cannot pull); after separation the face relaxes by ``c y' = -F_s(y)``.
Absorbed energy: damper power ``c w^2`` in contact plus ``F_s(y)^2 / c`` while the face relaxes.
Defaults from :data:`docking.quay.FENDER_DESIGN` (see :mod:`docking.quay`).
"""

from __future__ import annotations

import math

from .. import registry as _registry
from ..errors import check_nonnegative, check_positive
from . import ContactModel

__all__ = ["FenderContact", "FENDER"]


class FenderContact(ContactModel):
    """``F = k delta + c w`` while compressed (mode 1); the face relaxes when free (mode 0)."""

    name = "fender"
    keys = ("stiffness", "damping")
    description = "spring-damper fender: stiffness k, damping c (defaults from a full-scale design point)"
    constrained_mode = None
    rests_when_free = False        # a relaxing face moves (and dissipates) with every wall free
    #: a free wall's transition (contact) does not read its multiplier
    multiplier_free_modes = (0.0,)

    def configure(self, quay, thrusters, options):
        from ..quay import FENDER_DESIGN
        vessel = quay.vessel
        s = quay.L_ref / FENDER_DESIGN["L_pp"]
        vdes = FENDER_DESIGN["speed"] * math.sqrt(s)
        ddes = FENDER_DESIGN["deflection"] * s
        m22 = float(vessel.M[1, 1])
        curve, stiffness, damping = options.get("curve"), options.get("stiffness"), options.get("damping")
        if curve is not None:
            quay.curve = quay.check_curve(curve)
            k_lin = quay.curve[1][1] / quay.curve[0][1]
        else:
            quay.stiffness = check_positive("quay.stiffness",
                                            m22 * vdes ** 2 / ddes ** 2 if stiffness is None else stiffness, "N/m")
            k_lin = quay.stiffness
        if damping is None:
            damping = 2.0 * FENDER_DESIGN["damping_ratio"] * math.sqrt(k_lin * m22)
        quay.damping = check_nonnegative("quay.damping", damping, "N s/m")

    def wall_flow(self, quay, i, z, N, E, cp, sp, u, v, r, zdot):
        if z[4 * i] > 0.5:
            c, s, g3, p, w = quay.geometry(N, E, cp, sp, u, v, r, i)
            F = quay.spring(p) + quay.damping * w
            zdot[4 * i + 2] = quay.damping * w * w
            zdot[4 * i + 3] = w
            return c, s, g3, F
        y = z[4 * i + 3]
        if y > 0.0 and quay.damping > 0.0:
            Fy = quay.spring(y)
            zdot[4 * i + 3] = -Fy / quay.damping
            zdot[4 * i + 2] = Fy * Fy / quay.damping
        return None

    def transitions(self, quay, i, mode, z, p, lam_i, out):
        if mode < 0.5:
            out.append(((p - z[4 * i + 3]) / quay.L_ref, i, "contact"))
        else:
            out.append((-lam_i / quay.F_ref, i, "separate"))

    def apply(self, quay, kind, i, eta, nu, z, tau_ext, p, w):
        b = 4 * i
        if kind == "contact":
            z[b] = 1.0
            z[b + 1] = w
            z[b + 3] = p
        else:
            z[b] = 0.0
            z[b + 3] = max(p, 0.0)
        return nu, z

    def stored_energy(self, quay, mode, p, z_face):
        return quay.spring_energy(p if mode == 1 else z_face)


FENDER = _registry.CONTACT_MODELS.register("fender", FenderContact())
