"""Quay contact models as strategy objects, one file each (``step.py``, ``rigid.py``, ``fender.py``).

A contact model is what ``quay.model`` names: an object registered in
``docking.registry.CONTACT_MODELS``. :class:`docking.quay.Quay` owns what every model shares (the
wall geometry, the contact-state layout, the constraint multipliers of walls held at ``w = 0``,
impulses, the consistent contact set at a corner, reporting) and asks its model, per wall:

``configure(quay, thrusters, options)``
    validate and store the model's parameters on the quay (``quay.step_force``, ...);
``wall_flow(quay, i, z, N, E, cp, sp, u, v, r, zdot)``
    the wall's contact load in the current mode: ``None`` (none), :data:`CONSTRAINED` (the wall
    holds the vessel at ``w = 0``: the quay solves its multiplier) or ``(c, s, g3, F)``, a normal
    force ``F`` along ``G = (c, s, g3)``; may write the wall's contact-state rates into ``zdot``;
``transitions(quay, i, mode, z, p, lam_i, out)``
    append the wall's enabled transitions ``(value, wall, kind)``, due when ``value >= 0``;
``apply(quay, kind, i, eta, nu, z, tau_ext, p, w)``
    the jump of one transition: ``(nu+, z+)``;
``stored_energy(quay, mode, p, z_face)``
    energy held by the contact (J), for reports;
``free_guard(quay, eta, z)`` (optional, e.g. ``hull``)
    the jump guard when every wall is free, from the pose and the contact state alone;
``rest_in_corner(quay, eta, z, tau_ext, walls, released, nu_joint, nu_plain)`` (optional; the
impact models' :class:`ImpactContact` rule)
    the corner rule, asked by :meth:`docking.quay.Quay.project_into` (a plastic projection into a
    wall) when its impulse would release a held wall: hold it too, or let it go (the default, None);

and the attributes ``name``, ``keys`` (the ``[quay]`` scenario keys it reads),
``constrained_mode`` (the mode value of a wall held by a constraint, or None) and
``rests_when_free`` (with every wall free there is no contact force and no contact-state motion;
the plant then skips the model, and only arrivals can be due). With either, the plant's jump
guard with every wall free needs neither the velocity nor the load
(:meth:`docking.quay.Quay.free_jump_guard`). Optional: ``multiplier_free_modes``, the mode
values in which the model's ``transitions`` never read the wall's multiplier ``lam_i`` (step:
``(0.0, 1.0)``, rigid and fender: ``(0.0,)``); with every wall in one of them the jump guard and
the jump map skip the contact evaluation. Optional: ``gives_way(quay)``, ``(depth [m], why)``
where the model's force is bounded (step: 5 % of L_pp, F_q exceeded), so that a run deeper past a
wall fails the ``quay_held`` criterion; the default None is a wall that holds any load. A new
contact model is one file with a subclass and one ``CONTACT_MODELS.register`` call.
"""

from __future__ import annotations

import math

__all__ = ["ContactModel", "ImpactContact", "CONSTRAINED", "CORNER_COUPLING"]

#: ``wall_flow`` result of a wall held by a constraint (its multiplier is solved by the quay).
CONSTRAINED = object()

#: Default of ``quay.corner_hold``: the smallest corner coupling kappa (dimensionless,
#: :meth:`docking.quay.Quay.corner_coupling`) at which the impact models' corner rule
#: (:meth:`ImpactContact.rest_in_corner`) holds both walls. Assumed, because below it the
#: alternating impacts die out within a few (a round contracts the normal speeds more than
#: 1000-fold) and the thesis scenarios' corners have kappa <= 2.6e-4, while the 130 deg onshore-wind
#: corner that ended ZENO has 0.023 (docking/contact/step.py).
CORNER_COUPLING = 1e-3


class ContactModel:
    """Base class of the contact-model strategy objects (see the package docstring)."""

    name = ""
    keys = ()
    description = ""
    constrained_mode = None
    rests_when_free = True
    #: ``free_guard(quay, eta, z)`` (a method) where the model has one (package docstring)
    free_guard = None
    #: modes whose transitions never read the wall's multiplier (package docstring)
    multiplier_free_modes = ()

    def gives_way(self, quay):
        """``(depth [m], why)``: a penetration past which the model is no wall any more (its
        force is bounded and the load exceeded it), or None (the model holds any load). A run
        deeper than ``depth`` fails ``quay_held`` with ``why`` (:func:`docking.metrics.evaluate`)."""
        return None

    def quay_options(self, q):
        """Keyword arguments of :class:`docking.quay.Quay` taken from the ``[quay]`` table."""
        return {k: q[k] for k in self.keys if q.get(k) is not None}

    def build(self, walls, vessel, thrusters, q):
        """The :class:`docking.quay.Quay` of this model for a resolved ``[quay]`` table ``q``."""
        from ..quay import Quay
        return Quay(walls, self, vessel, thrusters, **self.quay_options(q))

    def configure(self, quay, thrusters, options):
        """Validate and store the model's parameters on ``quay``."""

    def wall_flow(self, quay, i, z, N, E, cp, sp, u, v, r, zdot):
        """Wall ``i``'s contact load in its mode: None, :data:`CONSTRAINED` or ``(c, s, g3, F)``
        (may write the wall's contact-state rates into ``zdot``; package docstring)."""
        return None

    def transitions(self, quay, i, mode, z, p, lam_i, out):
        """Append wall ``i``'s enabled transitions ``(value, wall, kind)`` to ``out``, each due
        when ``value >= 0`` (scaled by ``quay.L_ref`` or ``quay.F_ref``)."""

    def apply(self, quay, kind, i, eta, nu, z, tau_ext, p, w):
        """The jump of transition ``kind`` at wall ``i``: returns ``(nu+, z+)``."""
        return nu, z

    def stored_energy(self, quay, mode, p, z_face):
        """Energy held by the contact (J), for reports."""
        return 0.0

    def contact_penetration(self, quay, i, eta, p):
        """Penetration [m] reported for wall ``i`` (default ``p``, the contact point's)."""
        return p

    def rest_in_corner(self, quay, eta, z, tau_ext, walls, released, nu_joint, nu_plain):
        """The corner rule :meth:`docking.quay.Quay.project_into` asks when its plastic impulse would
        release held walls (see :meth:`ImpactContact.rest_in_corner`): ``(z+, lam)`` to hold every
        wall in ``walls``, or None to let ``released`` go. Default: None (no corner rule), so a model
        that uses ``project_into`` without one gets the plain projection."""
        return None

    def __repr__(self):
        return f"<contact model {self.name}>"


class ImpactContact(ContactModel):
    """What the step and rigid models share: free walls wait for an arrival at ``p = 0``; a wall
    held by a constraint is released when its multiplier turns negative; the corner rule
    (:meth:`rest_in_corner`)."""

    def tiny(self, quay):
        """Normal speed below which a located position transition is not checked for direction."""
        raise NotImplementedError

    def hold_limit(self, quay):
        """Largest multiplier [N] a held wall can give (a wall that would need more gives way)."""
        return math.inf

    def configure_corner(self, quay, options):
        """Store ``quay.corner_hold`` (the corner rule's threshold, :data:`CORNER_COUPLING` by default)."""
        from ..errors import check_range
        v = options.get("corner_hold")
        quay.corner_hold = check_range("quay.corner_hold", CORNER_COUPLING if v is None else v, 0.0, 1.0)

    def rest_in_corner(self, quay, eta, z, tau_ext, walls, released, nu_joint, nu_plain):
        """The corner rule: the limit of alternating plastic impacts on two coupled walls, taken at once.

        Asked by :meth:`docking.quay.Quay.project_into` when its plastic projection into wall
        ``i = walls[0]`` from the pre-jump ``(nu, z)`` would release held walls: ``walls`` are the
        walls of the joint impulse (``i``, then every held wall), ``nu_joint`` the velocity after
        it (w = 0 on all of them), ``released`` the held walls whose share of it would have to pull
        and ``nu_plain`` the velocity after the impulse without them (the plain model's answer).
        The walls' normals are coupled through the inverse mass matrix: a blow on wall i throws the
        vessel off a held wall k with ``w_k = -(G_k M^-1 G_i / G_i M^-1 G_i) w_i``, and the
        frictionless answer, to let k go, starts a sequence of alternating plastic impacts whose
        normal speeds shrink by the corner coupling kappa (:meth:`docking.quay.Quay.corner_coupling`)
        per round: a Zeno sequence whose limit is the vessel resting on both walls. Every released
        wall k is held too (the joint plastic impulse, w_i = w_k = 0) if

        * ``|w_k| <= tiny(quay)`` [m/s] after the plain projection (it would only creep away),
        * ``kappa_ik >= quay.corner_hold`` (``quay.corner_hold``, default :data:`CORNER_COUPLING`), and
        * with all of them held, every held wall's multiplier lies in ``[0, hold_limit(quay)]`` [N]
          (the load pushes the vessel into each wall and no wall gives way).

        Returns ``(z+, lam)``, the contact state with every wall in ``walls`` held and the
        multipliers there, or None (the walls in ``released`` let go). The joint projection is the
        M-orthogonal projection onto ``{w_i = w_k = 0}``, the limit of the alternating single-wall
        projections (von Neumann's alternating projections), and dissipates kinetic energy.
        """
        creep = self.tiny(quay)
        cp, sp = math.cos(eta[2]), math.sin(eta[2])
        u, v, r = float(nu_plain[0]), float(nu_plain[1]), float(nu_plain[2])
        i = walls[0]
        for k in released:
            if abs(quay.geometry(eta[0], eta[1], cp, sp, u, v, r, k)[4]) > creep:
                return None
            if quay.corner_coupling(eta[2], i, k) < quay.corner_hold:
                return None
        cm = self.constrained_mode
        z3 = list(z)
        for k in walls:
            z3[4 * k] = cm
        lam = quay._evaluate(eta, tuple(nu_joint.tolist()), z3, tau_ext)[6]
        top = self.hold_limit(quay)
        if all(lam[k] is not None and 0.0 <= lam[k] <= top for k in walls):
            return z3, lam
        return None

    def arrival(self, quay, kind, i, eta, nu, z, tau_ext, p, w):
        """The model's jump at an arrival (or, step, an exit)."""
        raise NotImplementedError

    def apply(self, quay, kind, i, eta, nu, z, tau_ext, p, w):
        """The impact models' jump: a release, a give-way, or an arrival (:meth:`arrival`)."""
        b = 4 * i
        if kind == "release":
            z[b] = 0.0
            # remember where it let go: a constrained vessel may sit a few nm (solver tolerance)
            # past the wall, and "arrive" must then wait for a real inward motion, not fire at once
            z[b + 3] = max(p, 0.0)
            return nu, z
        if kind == "give_way":
            z[b] = 1.0
            return nu, z
        # a position transition located with the vessel moving the other way is not a crossing
        # (clearly: beyond the mode's small-speed threshold; below it, contact logic decides)
        tiny = self.tiny(quay)
        if (kind == "arrive" and w < -tiny) or (kind == "exit" and w > tiny):
            if kind == "arrive":
                z[b + 3] = max(p, 0.0)       # moving out: re-arm the arrival beyond this point
            return nu, z
        if kind == "arrive":
            z[b + 3] = 0.0
        return self.arrival(quay, kind, i, eta, nu, z, tau_ext, p, w)
