"""The thesis's step contact force (2.8)-(2.10), with Filippov sliding.

``-F_q G`` whenever past the wall, F_q = 10 x the largest thrust force (thesis 2.1.4). The
discontinuous flow map is made integrable by a per-wall mode (0 outside, 1 inside) that a jump
flips at p = 0. The Filippov sliding motion on p = 0 is mode 2: entered when the vessel reaches
p = 0 with |w| <= ``slide_speed`` (or when the next bounce would be shorter than
``slide_length``) and the equivalent force lies in [0, F_q]; left when it leaves that interval
(see :mod:`docking.quay` for the whole model).

Corner rule (resting on two walls). When the vessel arrives at wall i while another wall k is
already sliding, the plastic projection ``w_i = w_k = 0`` may need wall k to pull (its impulse
< 0), because the walls' normals are coupled through the inverse mass matrix: a blow on wall i
throws the vessel off wall k with ``w_k = -(G_k M^-1 G_i / G_i M^-1 G_i) w_i``. The
frictionless answer is to let k go; the load brings the vessel back to k, whose arrival releases
i in turn, and so on: alternating plastic impacts whose normal speeds shrink by the factor

    kappa = (G_i M^-1 G_k)^2 / ((G_i M^-1 G_i) (G_k M^-1 G_k))   (dimensionless, in [0, 1])

per round (the squared cosine of the angle between the two normals in the kinetic metric), a
Zeno sequence whose limit is the vessel resting on both walls. Where kappa is tiny the sequence
dies out by itself in a few impacts (kappa = 1.3e-5 in s1_unb1_noreset's and 2.6e-4 in
s2_unb2_sw2's corner departure: three impacts each); where it is not (kappa = 0.023 with the
vessel turned ~19 deg in the corner under a 5.6 m/s onshore wind from 130 deg: tens of impacts,
the solver's accumulation detector ends the run ZENO) the model takes the limit at once
(:meth:`docking.contact.ImpactContact.rest_in_corner`, shared with the rigid model):

    at an arrival at wall i that becomes sliding, every sliding wall k that the projection
    releases is held too (mode 2, w_k = 0 by the joint plastic impulse) if
        |w_k| <= slide_speed [m/s] (it would only creep away),
        kappa_ik >= quay.corner_hold (default CORNER_COUPLING = 1e-3), and
        with all of them held, every multiplier lies in [0, F_q] [N] (the load pushes the vessel
        into each wall and no wall gives way).

The joint projection dissipates kinetic energy (the M-orthogonal projection onto
``{w_i = w_k = 0}``; booked on wall i), and is the limit of the alternating single-wall
projections (von Neumann's theorem; the short flows between the impacts aside). Physically: a
vessel pushed into a corner comes to rest against both walls, as a bouncing ball comes to rest,
instead of rattling between them ever faster. The threshold is
assumed, because below it (a round contracts the speeds more than 1000-fold) the plain
sequence ends within a few impacts and the thesis scenarios' metrics are those of the plain
model (``tests/docking/test_regression_metrics.py``); variants of the rule without the threshold
moved them (s1_unb1_noreset's slide distance by 1.6e-5 relative; s2_unb2_sw2's, whose corner
exchange happens at the instant of departure, by 4 %). ``quay.corner_hold = 1`` switches the rule
off (two distinct walls have kappa < 1).
"""

from __future__ import annotations

import math

from .. import registry as _registry
from ..errors import ConfigError, check_nonnegative, check_positive
from . import CONSTRAINED, CORNER_COUPLING, ImpactContact

__all__ = ["StepContact", "STEP", "CORNER_COUPLING"]


#: Penetration past which the step model's wall has given way, as a fraction of L_pp. Assumed:
#: a vessel held against the wall is 1e-4..1e-3 m in (model scale), 100x below this.
GIVES_WAY = 0.05


class StepContact(ImpactContact):
    """``-F_q G`` past the wall (mode 1), Filippov sliding on the wall (mode 2)."""

    name = "step"
    keys = ("corner_hold",)
    description = "thesis (2.8)-(2.10): constant force F_q = 10 x max thrust past the wall"
    constrained_mode = 2.0
    #: the modes whose transitions (arrive, exit) do not read the wall's multiplier
    #: (:meth:`docking.quay.Quay.jump_guard` and :meth:`~docking.quay.Quay.jump` then skip the contact
    #: evaluation)
    multiplier_free_modes = (0.0, 1.0)

    def gives_way(self, quay):
        # F_q is a bounded force: a load into the wall above it pushes the vessel through; 5 % of
        # L_pp (0.11 m on the cs3, 3.4 m full scale) is no quay (a held vessel is at 1e-4..1e-3 m)
        return GIVES_WAY * quay.L_ref, (f"the load into the wall exceeded the step model's force "
                                        f"F_q = {quay.step_force:.4g} N (thesis 2.1.4: 10 x the largest "
                                        f"thrust); quay.model = rigid, fender or hull do not give way")

    def configure(self, quay, thrusters, options):
        from ..thrusters import ThrusterParams
        step_force = options.get("step_force")
        if step_force is None:
            if not isinstance(thrusters, ThrusterParams):
                raise ConfigError("quay.step_force", "give step_force [N] or thrusters (F_q = 10 x max thrust)")
            step_force = 10.0 * max(thrusters.tau_max[0], thrusters.tau_max[1])
        vref, L = quay.v_ref, quay.L_ref
        quay.step_force = check_positive("quay.step_force", step_force, "N")
        s = options.get("slide_speed")
        quay.slide_speed = check_nonnegative("quay.slide_speed", 1e-3 * vref if s is None else s, "m/s")
        s = options.get("slide_length")
        quay.slide_length = check_nonnegative("quay.slide_length", 2.5e-3 * L if s is None else s, "m")
        self.configure_corner(quay, options)

    def wall_flow(self, quay, i, z, N, E, cp, sp, u, v, r, zdot):
        mode = z[4 * i]
        if mode < 0.5:
            return None
        if mode < 1.5:
            c, s, g3, p, w = quay.geometry(N, E, cp, sp, u, v, r, i)
            return c, s, g3, quay.step_force
        return CONSTRAINED

    def transitions(self, quay, i, mode, z, p, lam_i, out):
        if mode < 0.5:
            # hysteresis, as for "exit": a release at p ~ 0 cannot re-arrive at once
            out.append(((p - z[4 * i + 3]) / quay.L_ref - quay.hysteresis, i, "arrive"))
        elif mode > 1.5:
            out.append((-lam_i / quay.F_ref, i, "release"))
            out.append(((lam_i - quay.step_force) / quay.F_ref, i, "give_way"))
        else:
            # hysteresis: the exit cannot fire on the located entry point itself
            out.append((-p / quay.L_ref - quay.hysteresis, i, "exit"))

    def tiny(self, quay):
        return quay.slide_speed

    def arrival(self, quay, kind, i, eta, nu, z, tau_ext, p, w):
        b = 4 * i
        if kind == "arrive":
            z[b + 1] = w
        nu_p, z2, lam_i = quay.project_into(eta, nu, z, tau_ext, i, 2.0)
        if 0.0 <= lam_i <= self.hold_limit(quay):
            slide = abs(w) <= quay.slide_speed
            if not slide:
                # amplitude of the next bounce: w^2 m_eff / (2 a), a the smaller of the normal decelerations
                # outside (lam_i / m_eff) and inside ((F_q - lam_i) / m_eff)
                a_min = min(lam_i, quay.step_force - lam_i)
                amp = math.inf if a_min <= 0.0 else w * w * quay.effective_mass(eta[2], i) / (2.0 * a_min)
                slide = amp <= quay.slide_length
            if slide:
                z2[b + 2] += quay.kinetic_energy(nu) - quay.kinetic_energy(nu_p)
                return tuple(nu_p.tolist()), z2
        z[b] = 1.0 if kind == "arrive" else 0.0
        return nu, z

    def hold_limit(self, quay):
        return quay.step_force


STEP = _registry.CONTACT_MODELS.register("step", StepContact())
