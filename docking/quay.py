"""Quay walls and three contact models, written for an event-driven hybrid solver.

Geometry
--------
A :class:`Wall` is an infinite straight line through ``point = (N, E)`` [m]
with unit normal ``n = (cos beta, sin beta)`` in NED pointing *into the quay*
(thesis's quay-force angle beta, section 2.1.4). The thesis's corner at (3, 5)
with beta = [0, pi/2] is ``Wall((3, 5), 0)`` (line N = 3, quay to the north)
and ``Wall((3, 5), pi/2)`` (line E = 5, quay to the east); the vessel berths
at N < 3, E < 5.

For a contact point at body offset ``(x_o, y_o)`` from the reference point
(default 0: the thesis treats the vessel as a point, 5.1.4)::

    penetration   p = ((N, E) + R(psi)(x_o, y_o) - point) . n      (> 0: past the wall)
    distance      d = -p
    body normal   n_b = R(psi)^T n = (c, s) = (cos(beta - psi), sin(beta - psi))
    generalised   G = (c, s, x_o s - y_o c)       normal speed  w = G . nu = dp/dt
    tangent       T = (-s, c, x_o c + y_o s)      tangential speed v_t = T . nu

A normal contact force of magnitude lam >= 0 (pushing the vessel out of the
quay) is the body-frame load ``-lam G``; friction adds ``-mu lam sigma(v_t) T``.

Contact models
--------------
``step`` -- the thesis's (2.8)-(2.10)
    ``-F_q G`` whenever past the wall, F_q = 10 x the largest thrust force. A
    discontinuous flow map, made integrable by a per-wall mode (0 outside,
    1 inside) that a jump flips at p = 0, so each flow is smooth. The Filippov
    sliding motion on p = 0 is mode 2: entered when the vessel reaches p = 0
    (from either side) with |w| <= ``slide_speed``, and the equivalent force
    lam_eq (the lam that keeps dw/dt = 0) lies in [0, F_q] (or when the next
    bounce would be shorter than ``slide_length``, see :class:`Quay`); the normal velocity
    is then projected to 0 (a plastic impulse, its tiny energy is booked as
    dissipated). Mode 2 applies lam_eq and is left when lam_eq < 0 (to mode 0)
    or lam_eq > F_q (to mode 1, the quay gives way as in the thesis). Without
    this the bounce speeds of a vessel pushed at the wall decay only like 1/k
    and the simulation would chatter. In a corner, an arrival that would
    knock the vessel off a sliding wall at creeping speed holds both walls
    when they are kinetically coupled (:meth:`Quay.corner_coupling` >=
    ``quay.corner_hold``, default ``docking.contact.CORNER_COUPLING``): the
    limit of the alternating plastic impacts, which otherwise accumulate (ZENO);
    the rigid model has the same rule.
    Penetration after an impact at speed w is bounded by the kinematics
    ``w^2 / (2 a)``, ``a = (F_q - F_push) / m_eff``, ``m_eff = 1/(G . M^-1 G)``
    (:meth:`Quay.step_penetration_bound`); damping only makes it smaller.
``rigid``
    Impact is a jump of the velocity by an impulse along G through the contact
    point, ``nu+ = nu - (1 + e) w / (G . M^-1 G) M^-1 G`` so that
    ``w+ = -e w`` (coefficient of restitution e). If ``e w < rest_speed`` the
    impact is plastic (``w+ = 0``) and, if the net force pushes into the wall
    (lam >= 0 from dw/dt = 0), the wall goes to resting contact (mode 1) -- so
    the geometric bounce sequence ends after finitely many jumps instead of
    being Zeno. Mode 1 is left when lam crosses 0. Coulomb friction with
    coefficient ``friction`` acts along the wall in resting contact, with a
    smooth sign ``v_t / sqrt(v_t^2 + v_eps^2)`` (no stick mode).
``fender``
    A one-sided massless spring-damper at the wall line: force
    ``F = F_s(delta) + c w`` with deflection delta = p, ``F_s = k delta`` (or a
    rated reaction-deflection ``curve``). Contact begins when p reaches the
    fender face y and ends when F falls to 0 (a fender cannot pull); after
    separation the face relaxes by ``c y' = -F_s(y)``. Absorbed energy is
    integrated: damper power ``c w^2`` in contact plus ``F_s(y)^2 / c`` while
    the face relaxes.

``hull`` (:mod:`docking.contact.hull`)
    The quay acts on the hull outline (not the point): fenders at positions along walls of
    finite length (:attr:`Wall.extent`), the fender law per fender, the solid quay behind
    them, Coulomb friction with stiction (Karnopp 1985) and the yaw moment r x F of every
    contact point. The reported penetration is the hull's.

Contact state layout
--------------------
``Z_PER_WALL = 4`` floats per wall, wall i at ``z[4 i : 4 i + 4]``:

====  ==================  =========================================================
slot  name                meaning
====  ==================  =========================================================
0     ``mode``            discrete; step: 0 outside, 1 inside, 2 sliding;
                          rigid: 0 free, 1 resting; fender: 0 free, 1 compressed
1     ``impact_speed``    discrete; normal speed w [m/s] at the latest arrival at
                          the wall (set by the jump)
2     ``energy``          continuous; energy dissipated by the contact [J]
                          (rigid: impact losses + friction work; fender: damper;
                          step: velocity projections into sliding)
3     ``face``            continuous; fender face deflection y [m] (0 otherwise)
====  ==================  =========================================================

The closed loop evaluates, with ``tau_ext`` the body-frame load of everything
but the quay (thrust + wind + ...; the quay adds the vessel's own damping and
Coriolis terms itself, from the ``vessel`` it was built with)::

    nu_dot, tau_contact, z_dot = quay.flow(eta, nu, z, tau_ext)
    h = quay.jump_guard(eta, nu, z, tau_ext)       # D = {h >= 0}; continuous along flows
    nu_plus, z_plus = quay.jump(eta, nu, z, tau_ext)

``eta`` is not changed by any jump. All guards are dimensionless (positions /
L_pp, forces / (m g)), so the scheme is Froude-invariant.
"""

from __future__ import annotations

import bisect
import dataclasses
import math
from itertools import combinations
from operator import itemgetter
from typing import Tuple

import numpy as np

from . import registry as _registry
from .contact import CONSTRAINED
from .errors import ConfigError, check_finite
from .kinematics import G as GRAVITY
from .vessel import VesselDynamics, VesselParams

__all__ = ["Wall", "Quay", "ContactOutput", "MODELS", "Z_PER_WALL", "thesis_corner", "open_loop_system",
           "FENDER_DESIGN"]

#: The built-in contact models (docking.contact); ``docking.registry.CONTACT_MODELS`` lists all.
MODELS = ("step", "rigid", "fender")

Z_PER_WALL = 4

#: Full-scale design point behind the default fender (assumed, because no fender data for the thesis's
#: quay exist): a PSV of L_pp 59.13 m berthing at 0.3 m/s (upper end of side-berthing practice,
#: docs/references.md "Berthing practice") is stopped within a rated deflection of 0.5 m (typical of a
#: ~1 m cylindrical rubber fender at 50 % deflection), damping ratio 0.2. Both lengths and the speed are
#: Froude-scaled to the vessel by L_pp / 59.13.
FENDER_DESIGN = {"L_pp": 59.13, "speed": 0.3, "deflection": 0.5, "damping_ratio": 0.2}


_finite = check_finite


def _pair(field, value, what):
    """Two finite numbers, or ConfigError naming the field."""
    try:
        pt = tuple(value)
    except TypeError:
        raise ConfigError(field, f"must be {what}, got {value!r}") from None
    if len(pt) != 2:
        raise ConfigError(field, f"must be {what}, got {value!r}")
    return tuple(_finite(field, x) for x in pt)

#: Hysteresis of the position transitions (arrive, exit), as a fraction of L_pp (0.2 um for cs3).
#: It must exceed the solver's membership tolerance on guard values (hybrid.sets.DEFAULT_TOL =
#: 1e-9), or a state resting at the hysteresis counts as "in D" and jumps again at once.
HYSTERESIS = 1e-7

_VALUE = itemgetter(0)          # of a (value, wall, kind) transition


@dataclasses.dataclass(frozen=True)
class Wall:
    """One quay wall.

    Parameters
    ----------
    point : (float, float)
        A point (N, E) [m] on the wall line.
    beta : float
        Direction into the quay [rad, NED]; the quay force pushes along -(cos beta, sin beta).
    offset : (float, float)
        Body-frame (x forward, y starboard) [m] of the hull point that touches the wall
        (default (0, 0): the reference point, as in the thesis).
    extent : (float, float)
        The wall's ends as along-wall coordinates ``s = ((N, E) - point) . t`` [m], tangent
        ``t = (-sin beta, cos beta)``; default ``(-inf, inf)``, an endless line. Read by the
        ``hull`` contact model (a point beyond an end is not in contact); the point-vessel models
        (step, rigid, fender) treat every wall as the thesis does, an endless line.
    """

    point: Tuple[float, float]
    beta: float
    offset: Tuple[float, float] = (0.0, 0.0)
    extent: Tuple[float, float] = (-math.inf, math.inf)

    def __post_init__(self):
        self._validate("quay.wall")

    def _validate(self, name):
        object.__setattr__(self, "point", _pair(f"{name}.point", self.point, "(N, E) in m"))
        object.__setattr__(self, "beta", _finite(f"{name}.beta", self.beta))
        object.__setattr__(self, "offset", _pair(f"{name}.offset", self.offset, "(x, y) in m"))
        try:
            ext = tuple(float(a) for a in self.extent)
        except (TypeError, ValueError):
            raise ConfigError(f"{name}.extent", f"must be (s_start, s_end) in m, got {self.extent!r}") from None
        if len(ext) != 2 or any(math.isnan(a) for a in ext) or not ext[0] < ext[1]:
            raise ConfigError(f"{name}.extent", f"must be (s_start, s_end) in m with s_start < s_end, "
                                               f"got {self.extent!r}")
        object.__setattr__(self, "extent", ext)

    def along(self, N, E):
        """Along-wall coordinate s [m] of the point (N, E) (tangent ``(-sin beta, cos beta)``)."""
        return -(N - self.point[0]) * math.sin(self.beta) + (E - self.point[1]) * math.cos(self.beta)

    def penetration(self, eta):
        """p [m] (> 0 past the wall) of the contact point at pose ``eta``."""
        N, E, psi = eta
        cb, sb = math.cos(self.beta), math.sin(self.beta)
        c, s = cb * math.cos(psi) + sb * math.sin(psi), sb * math.cos(psi) - cb * math.sin(psi)
        return (N - self.point[0]) * cb + (E - self.point[1]) * sb + self.offset[0] * c + self.offset[1] * s

    def distance(self, eta):
        """Distance to the wall, -p [m]."""
        return -self.penetration(eta)


def make_quay(q, vessel, thrusters):
    """The :class:`Quay` of a resolved (and Froude-scaled) scenario ``[quay]`` table ``q``.

    The contact model named by ``q["model"]`` (a registered ``docking.registry.CONTACT_MODELS``
    entry) reads the keys it needs from ``q``.
    """
    betas = [math.radians(b) for b in q["beta"]]
    extents = wall_extents(betas, q.get("length"))
    walls = tuple(Wall(point=tuple(q["position"]), beta=b, extent=e) for b, e in zip(betas, extents))
    return _registry.CONTACT_MODELS.get(q["model"]).build(walls, vessel, thrusters, q)


def wall_extents(betas, length):
    """Along-wall extents ``(s_start, s_end)`` [m] of walls through one point (``quay.length``).

    ``length`` None: endless walls. One wall: a segment of that length centred on the point.
    Several walls (a corner): each starts at the common point and runs away from the other
    walls' quay sides (along the tangent direction whose sum of components along their
    into-quay normals is negative), so the corner's walls meet at the point and end at
    ``length``. ``length`` may be one number or one per wall.
    """
    n = len(betas)
    if length is None:
        return [(-math.inf, math.inf)] * n
    Ls = [float(length)] * n if not isinstance(length, (list, tuple)) else [float(a) for a in length]
    if len(Ls) == 1:
        Ls = Ls * n
    if len(Ls) != n:
        raise ConfigError("quay.length", f"must be one length or one per wall ({n}), got {length!r}")
    out = []
    for i, (b, L) in enumerate(zip(betas, Ls)):
        tx, ty = -math.sin(b), math.cos(b)
        lean = sum(tx * math.cos(bk) + ty * math.sin(bk) for k, bk in enumerate(betas) if k != i)
        if n == 1 or abs(lean) < 1e-9:
            out.append((-L / 2.0, L / 2.0))
        elif lean > 0:
            out.append((-L, 0.0))
        else:
            out.append((0.0, L))
    return out


def thesis_corner(point=(3.0, 5.0), beta=(0.0, math.pi / 2)):
    """The thesis's quay (5.2): walls N = 3 (beta 0) and E = 5 (beta pi/2)."""
    return tuple(Wall(point, b) for b in beta)


@dataclasses.dataclass(frozen=True)
class ContactOutput:
    """What a port engineer reads off one wall at one instant (SI units)."""

    in_contact: bool
    mode: int
    penetration: float   # p [m], > 0 past the wall (fender: deflection)
    distance: float      # -p [m]
    normal_speed: float  # w [m/s], > 0 towards the quay
    force: float         # normal contact force magnitude [N], >= 0 pushing out
    impact_speed: float  # w at the latest arrival [m/s]
    energy: float        # dissipated [J]
    stored: float        # fender spring energy [J] (0 for step and rigid)


def _check_distinct(walls):
    """Refuse two walls on one line whose extents overlap: one wall given twice, whose two
    constraints are one (their contact equations would be singular)."""
    for i, a in enumerate(walls):
        for j in range(i + 1, len(walls)):
            b = walls[j]
            if abs(math.remainder(a.beta - b.beta, 2.0 * math.pi)) > 1e-9:
                continue
            c, s = math.cos(a.beta), math.sin(a.beta)
            dn, de = b.point[0] - a.point[0], b.point[1] - a.point[1]
            scale = 1.0 + math.hypot(*a.point) + math.hypot(*b.point)
            if abs(dn * c + de * s) > 1e-9 * scale:
                continue                                   # parallel, not on one line
            shift = -dn * s + de * c                       # b's along-wall origin in a's coordinates
            lo, hi = max(a.extent[0], b.extent[0] + shift), min(a.extent[1], b.extent[1] + shift)
            if lo < hi:
                raise ConfigError("quay.walls", f"walls {i} and {j} are one wall (the same line, "
                                                f"{math.degrees(a.beta):g} deg, overlapping): give each wall once")


class Quay:
    """Walls plus a contact model; pure functions of (eta, nu, z, tau_ext).

    Parameters
    ----------
    walls : sequence of Wall
    model : str or docking.contact.ContactModel
        A registered contact model (``docking.registry.CONTACT_MODELS``: step, rigid, fender) or
        the strategy object itself; it reads the options below that concern it.
    vessel : VesselParams
        The vessel whose mass matrix, damping and Coriolis terms the contact
        constraints and impulses use.
    thrusters : ThrusterParams, optional
        Needed by ``step`` unless ``step_force`` is given.
    step_force : float, optional
        F_q [N]; default 10 x max(tau_max[0], tau_max[1]) (thesis 2.1.4).
    slide_speed : float, optional
        ``step``: largest |w| [m/s] at which an arrival at p = 0 becomes Filippov
        sliding; default 1e-3 sqrt(g L_pp) (4.4 mm/s for cs3; assumed, because it
        is well below model-scale berthing speeds, 18-55 mm/s, and ends the 1/k
        bounce sequence within tens of bounces; Froude-invariant).
    slide_length : float, optional
        ``step``: an arrival at p = 0 also becomes sliding when the next bounce
        would stay within this distance of the wall [m]: ``w^2 m_eff / (2 a) <=
        slide_length`` with ``a = min(lam_eq, F_q - lam_eq) / m_eff``. Default
        2.5e-3 L_pp (4.9 mm for cs3; assumed, because the exact Filippov bounce
        speeds of a pushed vessel decay only like 1/k -- hundreds of bounces to
        reach slide_speed -- and a bounce of a few mm is below what the thesis's
        point-vessel quay model resolves). Smaller values reproduce more of the
        thesis's chatter at the price of more jumps (about 1/sqrt(slide_length)).
    restitution : float
        ``rigid``: coefficient of restitution e in [0, 1]; default 0.5 (assumed,
        because no impact data exist for the thesis's quay).
    rest_speed : float, optional
        ``rigid``: rebound speeds below this [m/s] end in resting contact;
        default 1e-3 sqrt(g L_pp) (assumed, as slide_speed).
    friction : float
        ``rigid``: Coulomb coefficient mu >= 0 along the wall (default 0, as
        the thesis, 5.1.4).
    friction_speed : float, optional
        Regularisation speed of the friction sign [m/s]; default 1e-4 sqrt(g L_pp).
    stiffness : float, optional
        ``fender``: k [N/m]; default from :data:`FENDER_DESIGN`:
        k = M22 v_d^2 / delta_r^2 (1766 N/m for cs3).
    damping : float, optional
        ``fender``: c [N s/m] >= 0; default 2 zeta sqrt(k M22) (215 N s/m for cs3).
    curve : (sequence, sequence), optional
        ``fender``: rated reaction-deflection curve (deflections [m] increasing
        from 0, reactions [N] increasing from 0), linearly interpolated and
        extrapolated with the last slope; replaces ``stiffness``.
    """

    def __init__(self, walls, model="step", vessel=None, thrusters=None, *, step_force=None,
                 slide_speed=None, slide_length=None, restitution=0.5, rest_speed=None, friction=0.0, friction_speed=None,
                 stiffness=None, damping=None, curve=None, **model_options):
        if isinstance(walls, Wall):
            walls = (walls,)
        try:
            walls = tuple(walls)
        except TypeError:
            raise ConfigError("quay.walls", f"must be a sequence of Wall, got {walls!r}") from None
        if not walls:
            raise ConfigError("quay.walls", "must contain at least one wall")
        for i, w in enumerate(walls):
            if not isinstance(w, Wall):
                raise ConfigError(f"quay.walls[{i}]", f"must be a Wall, got {w!r}")
        _check_distinct(walls)
        self.walls = walls
        from .contact import ContactModel
        #: the contact-model strategy object (docking.contact); ``model`` is its name
        self.contact = model if isinstance(model, ContactModel) else _registry.CONTACT_MODELS.get(model)
        self.model = self.contact.name
        if not isinstance(vessel, VesselParams):
            raise ConfigError("quay.vessel", f"must be a VesselParams, got {vessel!r}")
        self.vessel = vessel
        self.vd = VesselDynamics(vessel)
        self.n_walls = len(walls)
        self.n_z = Z_PER_WALL * self.n_walls
        L, m = vessel.L_pp, vessel.mass
        vref = math.sqrt(GRAVITY * L)
        self.L_ref = L
        # Baumgarte gains of the contact constraints: wb = sqrt(g / L_pp) (2.2 rad/s for cs3;
        # assumed, because it is well above the vessel's bandwidth and Froude-invariant)
        wb = math.sqrt(GRAVITY / L)
        self._kb1, self._kb2 = 2.0 * wb, wb * wb
        self.F_ref = m * GRAVITY
        self.M_sym = 0.5 * (vessel.M + vessel.M.T)
        Mi = np.linalg.inv(vessel.M)
        self._Mi = tuple(tuple(float(a) for a in row) for row in Mi)
        # the same matrix as an array, for the impulses and effective masses (read-only: shared)
        self._Mi_arr = np.array(self._Mi)
        self._Mi_arr.setflags(write=False)

        # model parameters (all stored, unused ones at neutral values); the model sets its own
        self.step_force = 0.0
        self.slide_speed = 0.0
        self.slide_length = 0.0
        self.restitution = 0.0
        self.rest_speed = 0.0
        self.friction = 0.0
        self.friction_speed = 1.0
        self.stiffness = 0.0
        self.damping = 0.0
        self.curve = None
        self.v_ref = vref
        self.corner_hold = 1.0          # the impact models' corner rule: off unless the model sets it
        self.hysteresis = HYSTERESIS
        self.contact.configure(self, thrusters, dict(
            step_force=step_force, slide_speed=slide_speed, slide_length=slide_length, restitution=restitution,
            rest_speed=rest_speed, friction=friction, friction_speed=friction_speed, stiffness=stiffness,
            damping=damping, curve=curve, **model_options))
        #: with every wall free, the contact model exerts no force and its states do not move
        #: (step, rigid); the plant then skips the model in its flow map
        self.rests_when_free = bool(self.contact.rests_when_free)

        # precomputed per-wall geometry
        self._geo = tuple((math.cos(w.beta), math.sin(w.beta), w.point[0] * math.cos(w.beta)
                           + w.point[1] * math.sin(w.beta), w.offset[0], w.offset[1]) for w in walls)
        self._mode_slots = tuple(Z_PER_WALL * i for i in range(self.n_walls))
        # the wall's index and its mode slot in z with its geometry
        self._geo_mode = tuple((i, Z_PER_WALL * i) + g for i, g in enumerate(self._geo))
        self._free_guard = self.contact.free_guard
        #: with every wall free the jump guard depends on the pose and the contact state only
        #: (the model's ``free_guard``, or only arrivals are due): :meth:`free_jump_guard`
        self.free_guard_pose_only = self._free_guard is not None or self.rests_when_free
        # the modes whose transitions do not read the wall's multiplier (the model's
        # ``multiplier_free_modes``): with every wall in one, jump_guard needs no contact evaluation
        self._multiplier_free_modes = tuple(self.contact.multiplier_free_modes)

    # -- construction helpers --------------------------------------------------------
    @staticmethod
    def check_curve(curve):
        try:
            d, f = (tuple(_finite("quay.curve", x) for x in part) for part in curve)
        except (TypeError, ValueError):
            raise ConfigError("quay.curve", "must be (deflections [m], reactions [N])") from None
        if len(d) != len(f) or len(d) < 2:
            raise ConfigError("quay.curve", "must have equally many (>= 2) deflections and reactions")
        if d[0] != 0 or f[0] != 0:
            raise ConfigError("quay.curve", "must start at (0 m, 0 N)")
        if any(b <= a for a, b in zip(d, d[1:])) or any(b <= a for a, b in zip(f, f[1:])):
            raise ConfigError("quay.curve", "deflections and reactions must both increase")
        return d, f

    def initial_state(self, eta=None):
        """Contact state z0 (all walls free); raises ValueError if ``eta`` starts past a wall."""
        if eta is not None:
            for i, w in enumerate(self.walls):
                if w.penetration(eta) > 0:
                    raise ValueError(f"initial pose {tuple(eta)} is {w.penetration(eta):.3g} m past wall {i}")
        return (0.0,) * self.n_z

    @property
    def state_names(self):
        """Names of the z slots, ``wall0.mode, wall0.impact_speed, ...``."""
        return tuple(f"wall{i}.{s}" for i in range(self.n_walls)
                     for s in ("mode", "impact_speed", "energy", "face"))

    # -- fender spring -----------------------------------------------------------------
    def spring(self, d):
        """Fender: spring reaction at deflection ``d`` (N)."""
        if self.curve is None:
            return self.stiffness * d
        xs, fs = self.curve
        if d <= 0.0:
            return fs[1] / xs[1] * d
        k = bisect.bisect_right(xs, d) - 1
        if k >= len(xs) - 1:
            k = len(xs) - 2
        return fs[k] + (fs[k + 1] - fs[k]) * (d - xs[k]) / (xs[k + 1] - xs[k])

    def spring_energy(self, d):
        """Fender: energy stored at deflection ``d`` (J)."""
        if d <= 0.0:
            return 0.0
        if self.curve is None:
            return 0.5 * self.stiffness * d * d
        xs, fs = self.curve
        e, x0 = 0.0, 0.0
        for k in range(1, len(xs)):
            x1 = min(xs[k], d) if k < len(xs) - 1 else d
            if x1 > x0:
                e += 0.5 * (self.spring(x0) + self.spring(x1)) * (x1 - x0)
            x0 = x1
            if x0 >= d:
                break
        return e

    _spring_energy = spring_energy      # earlier private name

    # -- core evaluation -------------------------------------------------------------
    def geometry(self, N, E, cp, sp, u, v, r, i):
        """Wall ``i`` at a pose (cos/sin of the heading given) and velocity: ``(c, s, g3, p, w)``,
        the generalised normal ``G = (c, s, g3)``, the penetration p (m) and the normal speed w (m/s)."""
        cb, sb, pc, xo, yo = self._geo[i]
        c = cb * cp + sb * sp
        s = sb * cp - cb * sp
        g3 = xo * s - yo * c
        p = N * cb + E * sb - pc + xo * c + yo * s
        w = c * u + s * v + g3 * r
        return c, s, g3, p, w

    def _evaluate(self, eta, nu, z, tau_ext):
        """Contact load and per-wall multipliers for the current modes.

        Returns (cx, cy, cn, fx, fy, fn, lam, zdot) with (fx, fy, fn) the
        non-contact net load (tau_ext - (C + D) nu), lam a list (None where
        the wall is not in a constrained mode, else the normal force [N]).
        """
        N, E, psi = eta[0], eta[1], eta[2]
        u, v, r = nu[0], nu[1], nu[2]
        cp, sp = math.cos(psi), math.sin(psi)
        hx, hy, hn = self.vd.hydro(u, v, r)
        fx, fy, fn = tau_ext[0] - hx, tau_ext[1] - hy, tau_ext[2] - hn
        self._fnet = (fx, fy, fn)       # read by contact models with stiction (hull)
        cx = cy = cn = 0.0
        nw = self.n_walls
        lam = [None] * nw
        zdot = [0.0] * self.n_z
        cons = None
        wall_flow = self.contact.wall_flow
        for i in range(nw):
            res = wall_flow(self, i, z, N, E, cp, sp, u, v, r, zdot)
            if res is None:
                continue
            if res is CONSTRAINED:
                if cons is None:
                    cons = []
                cons.append(i)
                continue
            c, s, g3, F = res
            cx -= F * c
            cy -= F * s
            cn -= F * g3
            lam[i] = F
        if cons:
            # constraint multipliers: d/dt w_i = 0 for i in cons
            ax, ay, an = fx + cx, fy + cy, fn + cn
            (i00, i01, i02), (i10, i11, i12), (i20, i21, i22) = self._Mi
            a0 = i00 * ax + i01 * ay + i02 * an
            a1 = i10 * ax + i11 * ay + i12 * an
            a2 = i20 * ax + i21 * ay + i22 * an
            kb1, kb2 = self._kb1, self._kb2
            mu = self.friction
            one = len(cons) == 1            # the common case: its values stay the loop's locals
            rows = None if one else []
            for i in cons:
                c, s, g3, p, w = self.geometry(N, E, cp, sp, u, v, r, i)
                _, _, _, xo, yo = self._geo[i]
                gdot_nu = r * (s * u - c * v) - r * r * (xo * c + yo * s)
                # Baumgarte stabilisation (Baumgarte 1972): w' = -2 wb w - wb^2 p instead of w' = 0,
                # so integration error cannot let the constrained vessel drift into the wall
                b = gdot_nu + c * a0 + s * a1 + g3 * a2 + kb1 * w + kb2 * p
                # direction of the constraint load (normal + friction)
                if mu > 0.0:
                    t3 = xo * c + yo * s
                    vt = -s * u + c * v + t3 * r
                    sig = vt / math.sqrt(vt * vt + self.friction_speed ** 2)
                    dx, dy, dn = c - mu * sig * s, s + mu * sig * c, g3 + mu * sig * t3
                else:
                    vt = sig = 0.0
                    dx, dy, dn = c, s, g3
                m0 = i00 * dx + i01 * dy + i02 * dn
                m1 = i10 * dx + i11 * dy + i12 * dn
                m2 = i20 * dx + i21 * dy + i22 * dn
                if not one:
                    rows.append((i, c, s, g3, b, dx, dy, dn, m0, m1, m2, vt, sig))
            if one:
                loads = ((i, b / (c * m0 + s * m1 + g3 * m2), dx, dy, dn, vt, sig),)
            elif len(rows) == 2:
                r0, r1 = rows
                A00 = r0[1] * r0[8] + r0[2] * r0[9] + r0[3] * r0[10]
                A01 = r0[1] * r1[8] + r0[2] * r1[9] + r0[3] * r1[10]
                A10 = r1[1] * r0[8] + r1[2] * r0[9] + r1[3] * r0[10]
                A11 = r1[1] * r1[8] + r1[2] * r1[9] + r1[3] * r1[10]
                det = A00 * A11 - A01 * A10
                lams = ((r0[4] * A11 - A01 * r1[4]) / det, (A00 * r1[4] - A10 * r0[4]) / det)
            else:
                A = np.array([[ra[1] * rb[8] + ra[2] * rb[9] + ra[3] * rb[10] for rb in rows] for ra in rows])
                lams = tuple(np.linalg.lstsq(A, np.array([ra[4] for ra in rows]), rcond=None)[0].tolist())
            if not one:
                loads = [(row[0], L, row[5], row[6], row[7], row[11], row[12]) for row, L in zip(rows, lams)]
            for i, L, dx, dy, dn, vt, sig in loads:
                cx -= L * dx
                cy -= L * dy
                cn -= L * dn
                lam[i] = L
                if mu > 0.0:
                    zdot[4 * i + 2] = mu * abs(L) * sig * vt
        return cx, cy, cn, fx, fy, fn, lam, zdot

    # -- public flow ---------------------------------------------------------------------
    def flow(self, eta, nu, z, tau_ext):
        """Vessel acceleration, contact load and contact-state rates.

        Parameters
        ----------
        eta, nu : sequences of 3 floats
            Pose (N [m], E [m], psi [rad]) and body velocity (u, v [m/s], r [rad/s]).
        z : sequence of floats, length ``n_z``
            Contact state (module docstring).
        tau_ext : sequence of 3 floats
            Body-frame load of everything but the quay (X, Y [N], N [N m]).

        Returns
        -------
        nu_dot : tuple (3,)   [m/s^2, m/s^2, rad/s^2]
        tau_contact : tuple (3,)   [N, N, N m]
        z_dot : list (n_z,)
        """
        cx, cy, cn, fx, fy, fn, lam, zdot = self._evaluate(eta, nu, z, tau_ext)
        nu_dot = self.vd.minv(fx + cx, fy + cy, fn + cn)
        return nu_dot, (cx, cy, cn), zdot

    def contact_force(self, eta, nu, z, tau_ext):
        """Body-frame contact load (X [N], Y [N], N [N m])."""
        return self._evaluate(eta, nu, z, tau_ext)[:3]

    # -- transitions ----------------------------------------------------------------------
    def _transitions(self, eta, nu, z, lam):
        """List of (value, wall, kind) for every transition enabled by the current modes."""
        N, E, psi = eta[0], eta[1], eta[2]
        cp, sp = math.cos(psi), math.sin(psi)
        self._eta = eta                 # read by models whose guards need the whole pose (hull)
        out = []
        trans = self.contact.transitions
        for i, k, cb, sb, pc, xo, yo in self._geo_mode:
            # the penetration p of geometry()
            p = N * cb + E * sb - pc + xo * (cb * cp + sb * sp) + yo * (sb * cp - cb * sp)
            trans(self, i, z[k], z, p, lam[i], out)
        return out

    def guards(self, eta, nu, z, tau_ext):
        """Every enabled transition as ``(value, wall, kind)``; it is due when value >= 0.

        Values are dimensionless (p / L_pp, lam / (m g)) and continuous along flows.
        """
        lam = self._evaluate(eta, nu, z, tau_ext)[6]
        return self._transitions(eta, nu, z, lam)

    def jump_guard(self, eta, nu, z, tau_ext):
        """max of :meth:`guards` values: the jump set is ``{jump_guard >= 0}``."""
        if self.free_guard_pose_only:
            for k in self._mode_slots:
                if z[k] > 0.5:
                    break
            else:                                 # every wall free: the common case
                return self.free_jump_guard(eta, z)
        return self.contact_jump_guard(eta, nu, z, tau_ext)

    def contact_jump_guard(self, eta, nu, z, tau_ext):
        """:meth:`jump_guard` without its every-wall-free shortcut (the same value in every mode), for
        a caller that has made that test itself (:meth:`docking.plant.Plant.contact_guard`).

        ``tau_ext``: the load (3 floats), or a function of no arguments that returns it, called only
        where a transition reads a wall's multiplier (the plant's wind and thrust are then computed
        only where they count)."""
        return max(self._transitions(eta, nu, z, self._guard_multipliers(eta, nu, z, tau_ext)), key=_VALUE)[0]

    def _guard_multipliers(self, eta, nu, z, tau_ext):
        """The multipliers ``lam`` the transitions read: ``[None] * n_walls`` without a contact
        evaluation when every wall is in one of the model's ``multiplier_free_modes``. ``tau_ext``
        as for :meth:`contact_jump_guard`."""
        lf = self._multiplier_free_modes
        if lf:
            for k in self._mode_slots:
                if z[k] not in lf:
                    break
            else:                                 # no transition reads a multiplier: no contact load
                return [None] * self.n_walls
        if callable(tau_ext):
            tau_ext = tau_ext()
        return self._evaluate(eta, nu, z, tau_ext)[6]

    def free_jump_guard(self, eta, z):
        """:meth:`jump_guard` when every wall is free (mode 0), for a quay with
        :attr:`free_guard_pose_only`: the model's ``free_guard``, or the largest arrival guard."""
        if self._free_guard is not None:
            return self._free_guard(self, eta, z)
        N, E, psi = eta[0], eta[1], eta[2]
        cp, sp = math.cos(psi), math.sin(psi)
        Lr = self.L_ref
        best = -math.inf
        for _, k, cb, sb, pc, xo, yo in self._geo_mode:
            # (p - face) / L_pp - hysteresis, p the penetration of geometry(), the face in slot k + 3
            v = (N * cb + E * sb - pc + xo * (cb * cp + sb * sp) + yo * (sb * cp - cb * sp) - z[k + 3]) / Lr - HYSTERESIS
            if v > best:
                best = v
        return best

    def impulse(self, eta, nu, walls, targets):
        """Frictionless impulses along G_k (k in walls) giving normal speeds ``targets``; returns (nu+, Lambda)."""
        return self._impulse(self._normals(eta, walls), nu, targets)

    def _normals(self, eta, walls):
        """The generalised normals ``G_k = (c, s, g3)`` (k in walls) at pose ``eta``: a list of tuples."""
        cp, sp = math.cos(eta[2]), math.sin(eta[2])
        return [self.geometry(0.0, 0.0, cp, sp, 0.0, 0.0, 0.0, k)[:3] for k in walls]

    def _impulse(self, rows, nu, targets=None):
        """:meth:`impulse` along the normals ``rows`` (:meth:`_normals`); ``targets`` None: all 0."""
        Gm = np.array(rows)
        Mi = self._Mi_arr
        nu = np.asarray(nu, float)
        A = Gm @ Mi @ Gm.T
        rhs = Gm @ nu
        if targets is not None:             # (subtracting zeros would leave rhs as it is)
            rhs = rhs - np.asarray(targets, float)
        Lam = np.linalg.solve(A, rhs)
        return nu - Mi @ Gm.T @ Lam, Lam

    def kinetic_energy(self, nu):
        """``nu^T M nu / 2`` (J)."""
        nu = np.asarray(nu, float)
        return 0.5 * float(nu @ self.M_sym @ nu)

    def project_into(self, eta, nu, z, tau_ext, i, cmode):
        """Plastic impulse making w_i = 0 (keeping other constrained walls at w = 0); returns
        (nu+, z+, lam_i) with wall i in mode ``cmode`` and lam_i its multiplier there.

        Used by the impact models (:class:`docking.contact.ImpactContact`), open to any model. A
        held wall whose impulse would have to pull is released (mode 0) and the impulse re-solved
        without it, unless the model's corner rule (``rest_in_corner``: the impact models'
        :meth:`~docking.contact.ImpactContact.rest_in_corner`; a plain
        :class:`~docking.contact.ContactModel` has none), asked here with both impulses, holds
        it: then the joint impulse stands and every held wall stays held.
        """
        cm = self.contact.constrained_mode
        held = [k for k in range(self.n_walls) if k != i and abs(z[4 * k] - cm) < 0.5]
        ws = [i] + held
        rows = self._normals(eta, ws)
        nu_p, Lam = self._impulse(rows, nu)
        z2 = list(z)
        if held:
            pushes = Lam.tolist()[1:]
            released = [k for k, L in zip(held, pushes) if L < 0]
            if released:
                # the impulse without them: on wall i and the held walls that push
                nu_plain, _ = self._impulse([rows[0]] + [g for g, L in zip(rows[1:], pushes) if L >= 0], nu)
                joint = self.contact.rest_in_corner(self, eta, z, tau_ext, ws, released, nu_p, nu_plain)
                if joint is not None:
                    z2, lam = joint
                    return nu_p, z2, lam[i]
                for k in released:
                    z2[4 * k] = 0.0
                nu_p = nu_plain
        z2[4 * i] = cmode
        lam = self._evaluate(eta, tuple(nu_p.tolist()), z2, tau_ext)[6]
        return nu_p, z2, lam[i]

    def _apply(self, kind, i, eta, nu, z, tau_ext):
        """The jump of one transition (the model's ``apply``) on :meth:`jump`'s own ``z`` list."""
        nu = tuple(map(float, nu))
        c, s, g3, p, w = self.geometry(eta[0], eta[1], math.cos(eta[2]), math.sin(eta[2]), *nu, i)
        return self.contact.apply(self, kind, i, eta, nu, z, tau_ext, p, w)

    def _consistent_contacts(self, eta, nu, z, tau_ext):
        """Contact states with a complementary set of constrained walls, or None.

        Among the walls now in a constrained mode (step: sliding; rigid: resting), find the
        largest subset S such that every wall in S pushes (multiplier > 0) and every other
        one separates (its normal acceleration, with S held, is <= 0): the linear
        complementarity conditions of frictionless contact, solved by enumeration (a corner
        has two walls, so at most four subsets). A wall whose multiplier is zero to within
        1e-9 m g (the instant its release guard fires) counts as letting go, so the
        release is not undone at once.
        """
        tol_push = 1e-9 * self.F_ref
        tol_acc = 1e-9 * GRAVITY
        cm = self.contact.constrained_mode             # sliding (step) / resting (rigid)
        if cm is None:
            return None
        cand = [i for i in range(self.n_walls) if abs(z[4 * i] - cm) < 0.5]
        if len(cand) < 2:
            return None
        cp, sp = math.cos(eta[2]), math.sin(eta[2])
        u, v, r = nu
        for size in range(len(cand), -1, -1):
            for S in combinations(cand, size):
                zs = list(z)
                for i in cand:
                    if i not in S:
                        zs[4 * i] = 0.0
                        p = self.geometry(eta[0], eta[1], cp, sp, u, v, r, i)[3]
                        zs[4 * i + 3] = max(p, 0.0)
                cx, cy, cn, fx, fy, fn, lam, _ = self._evaluate(eta, nu, zs, tau_ext)
                if any(lam[i] is None or lam[i] <= tol_push for i in S):
                    continue
                a = self.vd.minv(fx + cx, fy + cy, fn + cn)
                ok = True
                for i in cand:
                    if i in S:
                        continue
                    c, s_, g3, p, w = self.geometry(eta[0], eta[1], cp, sp, u, v, r, i)
                    xo, yo = self._geo[i][3], self._geo[i][4]
                    wdot = r * (s_ * u - c * v) - r * r * (xo * c + yo * s_) + c * a[0] + s_ * a[1] + g3 * a[2]
                    if wdot > tol_acc:
                        ok = False
                        break
                if ok:
                    return zs
        return None

    def jump(self, eta, nu, z, tau_ext, tol=1e-12):
        """Apply the due transition(s): the one with the largest guard value, then any other wall's
        transition whose guard is >= -tol.

        Returns
        -------
        nu_plus : tuple (3,)
        z_plus : list (n_z,)
        """
        nu = tuple(map(float, nu))
        z = list(z)
        trans = sorted(self._transitions(eta, nu, z, self._guard_multipliers(eta, nu, z, tau_ext)),
                       key=lambda t: -t[0])
        if trans and trans[0][2] == "release":
            # releasing one of several constrained walls changes the others' multipliers (they are
            # coupled through M^-1): choose the whole consistent contact set at once, or the
            # walls would let go and re-arrive in turn forever (a corner at departure)
            zc = self._consistent_contacts(eta, nu, z, tau_ext)
            if zc is not None:
                return nu, zc
        done = set()
        first = True
        for value, i, kind in trans:
            if i in done or (not first and value < -tol):
                continue
            nu, z = self._apply(kind, i, eta, nu, z, tau_ext)
            done.add(i)
            first = False
        return nu, z

    # -- reporting ---------------------------------------------------------------------
    def outputs(self, eta, nu, z, tau_ext):
        """Per-wall :class:`ContactOutput` at one instant."""
        lam = self._evaluate(eta, nu, z, tau_ext)[6]
        cp, sp = math.cos(eta[2]), math.sin(eta[2])
        out = []
        for i in range(self.n_walls):
            c, s, g3, p, w = self.geometry(eta[0], eta[1], cp, sp, nu[0], nu[1], nu[2], i)
            mode = int(round(z[4 * i]))
            p = self.contact.contact_penetration(self, i, eta, p)
            F = lam[i] if lam[i] is not None else 0.0
            stored = self.contact.stored_energy(self, mode, p, z[4 * i + 3])
            out.append(ContactOutput(in_contact=mode > 0, mode=mode, penetration=p, distance=-p, normal_speed=w,
                                     force=F, impact_speed=z[4 * i + 1], energy=z[4 * i + 2], stored=stored))
        return tuple(out)

    def effective_mass(self, psi, wall=0):
        """m_eff = 1 / (G . M^-1 G) [kg] of wall ``wall`` at heading ``psi``."""
        G = np.array(self._normals((0.0, 0.0, psi), (wall,))[0])
        return 1.0 / float(G @ self._Mi_arr @ G)

    def corner_coupling(self, psi, i, k):
        """kappa = (G_i M^-1 G_k)^2 / ((G_i M^-1 G_i)(G_k M^-1 G_k)) of walls ``i``, ``k`` at heading
        ``psi`` [rad] (dimensionless, in [0, 1]): the factor by which one round of alternating plastic
        impacts on the two walls shrinks the normal speeds (0: the walls' normals are kinetically
        orthogonal, an impact on one leaves the other's normal speed unchanged)."""
        Mi = self._Mi_arr
        Gi, Gk = (np.array(g) for g in self._normals((0.0, 0.0, psi), (i, k)))
        GiM = Gi @ Mi
        gik = float(GiM @ Gk)
        return gik * gik / (float(GiM @ Gi) * float(Gk @ Mi @ Gk))

    def step_penetration_bound(self, psi, impact_speed, push=0.0, wall=0):
        """Largest penetration [m] of ``step`` after an impact at ``impact_speed`` [m/s] with a normal push
        ``push`` [N] into the wall: w^2 / (2 a), a = (F_q - push) / m_eff (inf if push >= F_q)."""
        a = (self.step_force - push) / self.effective_mass(psi, wall)
        return math.inf if a <= 0 else impact_speed ** 2 / (2.0 * a)


def open_loop_system(quay, tau_ext=(0.0, 0.0, 0.0)):
    """The vessel against the quay under a given load, as a :class:`hybrid.HybridSystem`.

    State ``x = (N, E, psi, u, v, r, z...)``. ``tau_ext`` is a body-frame load
    (3 floats) or a callable ``tau_ext(t, x) -> 3 floats``. A template for the
    closed loop and the system the quay tests and benchmark run.
    """
    import hybrid
    from hybrid.sets import Sublevel, everywhere

    if callable(tau_ext):
        load = tau_ext
    else:
        const = tuple(float(a) for a in tau_ext)
        load = lambda t, x: const  # noqa: E731
    n = 6 + quay.n_z

    def f(x, t):
        xl = x.tolist()
        eta, nu, z = xl[0:3], xl[3:6], xl[6:]
        nd, _, zd = quay.flow(eta, nu, z, load(t, xl))
        psi = eta[2]
        c, s = math.cos(psi), math.sin(psi)
        u, v, r = nu
        out = [c * u - s * v, s * u + c * v, r, nd[0], nd[1], nd[2]]
        out.extend(zd)
        return np.array(out)

    def h(x, t):
        xl = x.tolist()
        return -quay.jump_guard(xl[0:3], xl[3:6], xl[6:], load(t, xl))

    def g(x, t):
        xl = x.tolist()
        nu, z = quay.jump(xl[0:3], xl[3:6], xl[6:], load(t, xl))
        return np.array(xl[0:3] + list(nu) + list(z))

    names = ("N", "E", "psi", "u", "v", "r") + quay.state_names
    return hybrid.HybridSystem(f, g, flow_set=everywhere, jump_set=Sublevel(h, name="quay"),
                               state_names=names, dimension=n, name=f"vessel+quay({quay.model})")
