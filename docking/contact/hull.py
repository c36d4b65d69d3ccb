"""Hull contact: the quay acts on the hull outline through fenders along walls of finite length.

The thesis treats the vessel as a point (5.1.4); this model lets the quay touch the drawn hull.

Geometry
    The hull is the polygon :func:`docking.vessel.outline` (L_oa, beam; convex, so its deepest
    point past a straight wall is a vertex). Each wall is a segment ``extent = (s_start, s_end)``
    along its tangent ``t = (-sin beta, cos beta)`` (:class:`docking.quay.Wall`); the wall line
    is the line of the fender faces. In wall coordinates a hull point has an along-wall ``s`` and
    a penetration ``p`` (> 0 past the fender line). A point whose ``s`` lies outside the segment
    is not in contact (so two quays, or a quay end, can be modelled).
Fenders
    Discrete fenders at along-wall positions ``s_f`` (``quay.fenders``, or one every
    ``quay.fender_spacing``, default 0.15 L_oa: PIANC 2002 rule of thumb). Fender f is compressed
    by ``delta_f``, the deepest point of the hull's outline on the line ``s = s_f`` (the exact
    intersection of that line with the polygon), and pushes with the fender model's law
    (:class:`docking.contact.fender.FenderContact`: ``F = F_s(delta) + c w``, linear or rated
    curve, same defaults), one-sided (``F >= 0``), at that hull point, along the wall normal.
    ``w`` is the normal speed of the hull's material point there. Its moment about the reference
    point is ``r x F`` through the generalised normal ``G = (c, s, x s - y c)``.
Solid quay
    Behind the fenders, at ``p = h`` (``quay.fender_projection``, default twice the design
    deflection), is the quay itself. A hull vertex past it is pushed back by a stiff penalty
    spring-damper ``k_q (p - h) + c_q w`` with ``k_q = 100 k`` and critical damping on the sway
    mass (assumed, because concrete is rigid on the scale of a fender and 100 k keeps the
    contact frequency, 10 sqrt(k/m), well inside what the solver resolves).
Friction with stiction
    Coulomb friction acts along the wall at the force-weighted centre of the wall's contact
    points, bounded by the wall's total normal force N. It follows Karnopp's stick-slip model
    (Karnopp 1985, ASME J. Dyn. Syst. Meas. Control 107:100-103): outside a dead band
    ``|v_t| < v_s`` the force is kinetic, ``-mu_k N sign(v_t)``; inside it the force is what
    holds the tangential acceleration at ``-omega v_t`` (stick, with a velocity restoring rate
    ``omega = sqrt(g / L_pp)``), as long as that is within ``mu_s N``, else kinetic (slip).
    Karnopp's model is chosen because it has true stiction (a pushed vessel below ``mu_s N`` does
    not creep, unlike a regularised ``tanh`` law) without the stiff tangential spring of a
    bristle model; the dead band ``v_s = 1e-4 sqrt(g L_pp)`` (0.44 mm/s for cs3) is the only
    regularisation (assumed, because it is far below berthing speeds). The stick force neglects
    the coupling with a second wall's friction (a corner): each wall sticks on its own.
Modes (hybrid)
    Per wall, mode 0 (free) or 1 (in contact). The jump "touch" fires when the first hull point
    reaches a fender (``delta_f = 0``) or the solid quay, and records the normal speed there
    (``impact_speed``); "leave" when the last lets go. Within mode 1, fenders engage and release
    without jumps (the force of a fender starts at ``c w``; the integrator's step control takes
    that). Dissipated energy (damping, friction, and the spring energy a fender still holds when
    the hull leaves it faster than its face relaxes, ``-F_s w`` while ``F_s + c w < 0``) is
    integrated in the wall's ``energy`` slot, so that kinetic + stored + dissipated is conserved.

Reported penetration (:class:`docking.quay.ContactOutput`) is the hull's: the deepest hull vertex
past the fender line within the segment, so the drawn hull crosses the quay line by exactly
the reported penetration.
"""

from __future__ import annotations

import math

import numpy as np

from .. import registry as _registry
from ..errors import ConfigError, check_nonnegative, check_positive
from ..kinematics import G as GRAVITY

from . import ContactModel

_registry.CONTACT_MODELS.names()      # register the built-ins first, in their order (step, rigid, fender, hull)
from .fender import FenderContact  # noqa: E402

__all__ = ["HullContact", "HULL", "hull_contact_points"]

#: Solid quay stiffness as a multiple of the fender stiffness (assumed, see the module docstring).
QUAY_STIFFNESS_FACTOR = 100.0
#: Default fender pitch as a fraction of L_oa (PIANC 2002 WG33 4.4 rule of thumb, verify).
FENDER_PITCH = 0.15
#: The most fenders along the hull's length that ``quay.fender_spacing`` may give (L_oa / spacing):
#: the bound ``quay.fenders`` has (64 positions). Assumed: a pitch below L_oa / 64 is no longer a
#: discrete fender (PIANC 2002's pitch is 0.15 L_oa, 7 fenders); every contact evaluation visits them.
MAX_FENDERS_ALONG_HULL = 64
#: Poses per wall kept by the contact-point memo (:meth:`HullContact._contacts`): the hybrid
#: solver's default ``event_scan`` (4 guard samples inside a step), the step's end and one more.
MEMO_POSES = 6
#: Along-wall margin of the edge filter in :meth:`HullContact._contacts_at` [m]: far below any
#: distance that matters, and its square (1e-300) is still a normal float, so no product underflows.
TINY = 1e-150


def _wall_frame(quay, i, N, E, cp, sp):
    """Wall ``i``'s body normal (c, s) and the (s, p) of the hull reference point."""
    cb, sb, pc = quay._geo[i][0], quay._geo[i][1], quay._geo[i][2]
    c = cb * cp + sb * sp
    s = sb * cp - cb * sp
    p0 = N * cb + E * sb - pc
    s0 = -N * sb + E * cb - quay._hull_st0[i]
    return c, s, p0, s0


class HullContact(ContactModel):
    """Hull outline against fenders on finite walls, Karnopp friction (see the module docstring)."""

    name = "hull"
    keys = ("stiffness", "damping", "friction", "friction_static", "fenders", "fender_spacing",
            "fender_projection")
    description = ("hull outline against fenders along finite walls (fender law per fender), Coulomb "
                   "friction with stiction, yaw moment r x F")
    constrained_mode = None
    rests_when_free = True

    def configure(self, quay, thrusters, options):
        from ..quay import FENDER_DESIGN
        from ..vessel import outline
        FenderContact().configure(quay, thrusters, options)     # the fender law: k (or curve), c
        vessel = quay.vessel
        mu = check_nonnegative("quay.friction", options.get("friction") or 0.0)
        mus = options.get("friction_static")
        mus = mu if mus is None else check_nonnegative("quay.friction_static", mus)
        if mus < mu:
            raise ConfigError("quay.friction_static", f"must be >= quay.friction = {mu:g} (static friction "
                                                      f"is at least the kinetic), got {mus:g}")
        quay.friction, quay.friction_static = mu, mus
        vref = quay.v_ref
        fs = options.get("friction_speed")
        quay.friction_speed = check_positive("quay.friction_speed", 1e-4 * vref if fs is None else fs, "m/s")
        quay.stick_rate = math.sqrt(GRAVITY / quay.L_ref)
        s = quay.L_ref / FENDER_DESIGN["L_pp"]
        h = options.get("fender_projection")
        quay.fender_projection = check_positive(
            "quay.fender_projection", 2.0 * FENDER_DESIGN["deflection"] * s if h is None else h, "m")
        k_lin = quay.stiffness if quay.curve is None else quay.curve[1][1] / quay.curve[0][1]
        m22 = float(vessel.M[1, 1])
        quay.quay_stiffness = QUAY_STIFFNESS_FACTOR * k_lin
        quay.quay_damping = 2.0 * math.sqrt(quay.quay_stiffness * m22)
        pitch = options.get("fender_spacing")
        quay.fender_spacing = check_positive("quay.fender_spacing",
                                             FENDER_PITCH * vessel.L_oa if pitch is None else pitch, "m")
        if vessel.L_oa / quay.fender_spacing > MAX_FENDERS_ALONG_HULL:
            # each contact evaluation visits the fenders along the hull: bound them, as quay.fenders is
            raise ConfigError("quay.fender_spacing", f"must be >= {vessel.L_oa / MAX_FENDERS_ALONG_HULL:.4g} m "
                                                     f"(at most {MAX_FENDERS_ALONG_HULL} fenders along the "
                                                     f"{vessel.L_oa:g} m hull, as quay.fenders lists at most 64), "
                                                     f"got {quay.fender_spacing:g}")
        pts = outline(vessel)[:-1]
        quay._hull_pts = tuple((float(x), float(y)) for x, y in pts)
        walls = quay.walls
        quay._hull_st0 = tuple(-w.point[0] * math.sin(w.beta) + w.point[1] * math.cos(w.beta) for w in walls)
        fenders = options.get("fenders")
        quay._hull_fenders = []
        for i, w in enumerate(walls):
            a, b = w.extent
            sign = -1.0 if (b == 0.0 and a < 0.0) else 1.0       # corner wall running along -t
            if fenders is not None:
                fl = sorted(sign * float(x) for x in fenders)
                bad = [x for x in fl if not a <= x <= b]
                if bad:
                    raise ConfigError("quay.fenders", f"position {sign * bad[0]:g} m is off wall {i} "
                                                      f"(along-wall extent [{a:g}, {b:g}] m)")
                quay._hull_fenders.append(("list", tuple(fl)))
            else:
                d = quay.fender_spacing
                off = (a + d / 2.0) if math.isfinite(a) else ((b - d / 2.0) if math.isfinite(b) else d / 2.0)
                quay._hull_fenders.append(("lattice", (off, d, a, b)))
        quay._hull_stored = [0.0] * quay.n_walls
        quay._hull_memo = [None] * quay.n_walls          # _contacts at the last poses of each wall

    # -- geometry --------------------------------------------------------------------------------
    def _points(self, quay, i, N, E, cp, sp):
        """Hull vertices in wall ``i``'s frame: list of (s, p, x, y), and (c, s)."""
        c, s, p0, s0 = _wall_frame(quay, i, N, E, cp, sp)
        return [(s0 - x * s + y * c, p0 + x * c + y * s, x, y) for x, y in quay._hull_pts], c, s

    def _fender_positions(self, quay, i, smin, smax):
        kind, data = quay._hull_fenders[i]
        if kind == "list":
            return [f for f in data if smin <= f <= smax]
        off, d, a, b = data
        lo = a if a > smin else smin                 # max(smin, a), min(smax, b)
        hi = b if b < smax else smax
        if lo > hi:
            return []
        k0, k1 = math.ceil((lo - off) / d), math.floor((hi - off) / d)
        return [off + k * d for k in range(k0, k1 + 1)]

    def _contacts(self, quay, i, N, E, cp, sp):
        """Every contact point of wall ``i``: list of (kind, depth, x, y) with kind "fender" (depth =
        compression) or "quay" (depth = p - h, a vertex past the solid quay), and (c, s), the
        hull's deepest in-segment vertex p (or None).

        Kept for the last :data:`MEMO_POSES` poses of each wall (``quay._hull_memo``): a guard
        call evaluates the contact load (:meth:`wall_flow`) and then the transitions
        (:meth:`measure`) at the same pose, ``Quay.outputs`` the load and then the penetration
        (:meth:`contact_penetration`), and the solver evaluates the guards at the end state of a
        step, whose flow map it evaluated (the step's last stage) before the guards at the
        step's interior scan points. The result is a function of ``(i, N, E, cp, sp)`` and of
        the quay's configuration alone, so it is reused only for exactly those floats (and the
        same configuration, set by :meth:`configure`, which clears the memo); callers do not
        modify it.
        """
        memo = getattr(quay, "_hull_memo", None)
        if memo is None:
            return self._contacts_at(quay, i, N, E, cp, sp)
        key = (N, E, cp, sp, quay.fender_projection)
        kept = memo[i]
        if kept is None:
            kept = memo[i] = []
        else:
            for k, res in reversed(kept):                # newest first
                if k == key:
                    return res
        res = self._contacts_at(quay, i, N, E, cp, sp)
        if len(kept) == MEMO_POSES:
            del kept[0]
        kept.append((key, res))
        return res

    def _contacts_at(self, quay, i, N, E, cp, sp):
        """:meth:`_contacts`, computed."""
        c, s, p0, s0 = _wall_frame(quay, i, N, E, cp, sp)
        hull = quay._hull_pts
        ss = [s0 - x * s + y * c for x, y in hull]           # the (s, p) of _points
        ps = [p0 + x * c + y * s for x, y in hull]
        smin = min(ss)
        smax = max(ss)
        a, b = quay.walls[i].extent
        if a <= smin and smax <= b:                          # the whole hull is within the segment
            pin, hin = ps, hull
        else:
            pin = [pj for sj, pj in zip(ss, ps) if a <= sj <= b]
            hin = [q for sj, q in zip(ss, hull) if a <= sj <= b]
        deepest = max(pin) if pin else None
        h = quay.fender_projection
        # no in-segment vertex is deeper than the deepest one
        out = [("quay", pj - h, x, y) for pj, (x, y) in zip(pin, hin) if pj > h] if pin and deepest > h else []
        fenders = self._fender_positions(quay, i, smin, smax)
        if fenders:
            n = len(hull)
            sn = ss[1:]                                      # edge k runs from vertex k to k + 1 (mod n)
            sn.append(ss[0])
            pn = ps[1:]
            pn.append(ps[0])
            edges = None
            if len(fenders) > 2:                             # (for one or two it costs more than it saves)
                # only the edges that can cross a fender's line: an edge entirely short of the
                # first fender by more than TINY (or past the last one) has (s1 - sf) * (s2 - sf)
                # > TINY**2 > 0 for every fender (rounding is monotone), and one with s1 == s2 is
                # skipped for every fender too
                f0, f1 = fenders[0], fenders[-1]
                edges = [(k, s1, s2) for k, s1, s2 in zip(range(n), ss, sn) if s1 != s2 and not (
                    f0 - s1 > TINY and f0 - s2 > TINY or s1 - f1 > TINY and s2 - f1 > TINY)]
            for sf in fenders:
                best = None
                for k, s1, s2 in zip(range(n), ss, sn) if edges is None else edges:
                    if (s1 - sf) * (s2 - sf) > 0.0 or s1 == s2:
                        continue
                    f = (sf - s1) / (s2 - s1)
                    p1 = ps[k]
                    pf = p1 + f * (pn[k] - p1)
                    if best is None or pf > best:
                        best, kb, fb = pf, k, f
                if best is not None:
                    x1, y1 = hull[kb]
                    x2, y2 = hull[kb + 1 if kb + 1 < n else 0]
                    out.append(("fender", best, x1 + fb * (x2 - x1), y1 + fb * (y2 - y1)))
        return out, c, s, deepest

    def measure(self, quay, i, N, E, cp, sp):
        """Signed contact measure of wall ``i`` [m]: the largest fender compression or depth past
        the solid quay (>= 0: in contact); a negative value when clear."""
        c, s, p0, s0 = _wall_frame(quay, i, N, E, cp, sp)
        pmax = max([p0 + x * c + y * s for x, y in quay._hull_pts])
        if pmax < -1e-3 * quay.L_ref:
            return pmax                     # far: a (negative) bound is enough for the guard
        contacts, c, s, deepest = self._contacts(quay, i, N, E, cp, sp)
        if not contacts:
            return -1e-3 * quay.L_ref
        return max([q[1] for q in contacts])

    # -- the strategy interface ------------------------------------------------------------------
    def free_guard(self, quay, eta, z):
        N, E, psi = eta[0], eta[1], eta[2]
        cp, sp = math.cos(psi), math.sin(psi)
        best = -math.inf
        for i in range(quay.n_walls):
            v = self.measure(quay, i, N, E, cp, sp) / quay.L_ref - quay.hysteresis
            if v > best:
                best = v
        return best

    def wall_flow(self, quay, i, z, N, E, cp, sp, u, v, r, zdot):
        if z[4 * i] < 0.5:
            quay._hull_stored[i] = 0.0
            return None
        contacts, c, s, deepest = self._contacts(quay, i, N, E, cp, sp)
        X = Y = Nm = 0.0
        Fn = xm = ym = 0.0
        diss = stored = 0.0
        spring, spring_energy, cf = quay.spring, quay.spring_energy, quay.damping
        kq, cq = quay.quay_stiffness, quay.quay_damping
        for kind, d, x, y in contacts:
            fender = kind == "fender"
            if fender and d <= 0.0:
                continue
            g3 = x * s - y * c
            w = c * u + s * v + g3 * r
            if fender:
                Fs = spring(d)
                F = Fs + cf * w
                stored += spring_energy(d)
                cd = cf
            else:
                F = kq * d + cq * w
                stored += 0.5 * kq * d * d
                cd = cq
            if F <= 0.0:
                # a fender cannot pull: its face lets go of the receding hull and relaxes through
                # its own damper, dissipating the spring energy released as delta falls
                if fender and w < 0.0:
                    diss -= Fs * w
                continue
            diss += cd * w * w
            X -= F * c
            Y -= F * s
            Nm -= F * g3
            Fn += F
            xm += F * x
            ym += F * y
        quay._hull_stored[i] = stored
        # friction: solved jointly for every wall in contact once the last of them is reached
        # (two sticking walls of a corner are coupled through M^-1)
        for k in range(i):
            if z[4 * k] > 0.5:
                break
        else:                                       # the first wall in contact
            quay._hull_pending = []
        zdot[4 * i + 2] = diss
        if Fn > 0.0 and quay.friction_static > 0.0:
            xm /= Fn
            ym /= Fn
            t3 = xm * c + ym * s
            quay._hull_pending.append((i, Fn, c, s, t3, xm, ym, X, Y, Nm))
        extra = (0.0, 0.0, 0.0)
        for k in range(i + 1, quay.n_walls):
            if z[4 * k] > 0.5:
                break
        else:                                       # the last wall in contact
            if quay._hull_pending:
                extra = self._friction(quay, quay._hull_pending, u, v, r, zdot)
        X, Y, Nm = X + extra[0], Y + extra[1], Nm + extra[2]
        if Fn <= 0.0:
            if extra != (0.0, 0.0, 0.0):
                # no normal force here, but the walls' joint friction is carried by this wall's load
                # (as a vanishing "normal force" eps along a scaled direction: the load is exact)
                eps = 1e-12 * quay.F_ref
                return -X / eps, -Y / eps, -Nm / eps, eps
            return None
        return -X / Fn, -Y / Fn, -Nm / Fn, Fn

    def _friction(self, quay, rows, u, v, r, zdot):
        """Karnopp friction of the walls in ``rows`` together: kinetic outside the dead band; inside
        it the forces that hold every sticking wall's dv_t/dt = -omega v_t (one linear solve), each
        within mu_s N, else kinetic. Returns the summed body load; books the friction power."""
        mus, mu, vs = quay.friction_static, quay.friction, quay.friction_speed
        fx, fy, fn = quay._fnet
        nX = sum(rw[7] for rw in rows)
        nY = sum(rw[8] for rw in rows)
        nN = sum(rw[9] for rw in rows)
        T = [(-rw[3], rw[2], rw[4]) for rw in rows]
        vt = [t[0] * u + t[1] * v + t[2] * r for t in T]
        phi = [0.0] * len(rows)
        stick = []
        for k, rw in enumerate(rows):
            if abs(vt[k]) < vs:
                stick.append(k)
            else:
                phi[k] = -math.copysign(mu * rw[1], vt[k])
        minv = quay.vd.minv
        while stick:
            kx = nX + sum(phi[k] * T[k][0] for k in range(len(rows)) if k not in stick)
            ky = nY + sum(phi[k] * T[k][1] for k in range(len(rows)) if k not in stick)
            kn = nN + sum(phi[k] * T[k][2] for k in range(len(rows)) if k not in stick)
            a = minv(fx + kx, fy + ky, fn + kn)
            mts = [minv(*T[k]) for k in stick]
            A = np.array([[T[k][0] * mt[0] + T[k][1] * mt[1] + T[k][2] * mt[2] for mt in mts] for k in stick])
            bvec = []
            for k in stick:
                c, s_, xm, ym = rows[k][2], rows[k][3], rows[k][5], rows[k][6]
                tdot_nu = r * (c * u + s_ * v) + r * r * (xm * s_ - ym * c)
                bvec.append(-quay.stick_rate * vt[k] - tdot_nu - (T[k][0] * a[0] + T[k][1] * a[1] + T[k][2] * a[2]))
            sol = np.linalg.solve(A, np.array(bvec)) if len(stick) > 1 else [bvec[0] / A[0, 0]]
            over = [k for k, f in zip(stick, sol) if abs(f) > mus * rows[k][1]]
            if not over:
                for k, f in zip(stick, sol):
                    phi[k] = float(f)
                break
            for k, f in zip(stick, sol):
                if k in over:
                    phi[k] = math.copysign(mu * rows[k][1], float(f))     # slips
            stick = [k for k in stick if k not in over]
        X = Y = Nm = 0.0
        for k, rw in enumerate(rows):
            X += phi[k] * T[k][0]
            Y += phi[k] * T[k][1]
            Nm += phi[k] * T[k][2]
            zdot[4 * rw[0] + 2] -= phi[k] * vt[k]
        return X, Y, Nm

    def transitions(self, quay, i, mode, z, p, lam_i, out):
        eta = quay._eta
        m = self.measure(quay, i, eta[0], eta[1], math.cos(eta[2]), math.sin(eta[2])) / quay.L_ref
        if mode < 0.5:
            out.append((m - quay.hysteresis, i, "touch"))
        else:
            out.append((-m - quay.hysteresis, i, "leave"))

    def apply(self, quay, kind, i, eta, nu, z, tau_ext, p, w):
        b = 4 * i
        if kind == "touch":
            z[b] = 1.0
            N, E, psi = eta
            cp, sp = math.cos(psi), math.sin(psi)
            contacts, c, s, _ = self._contacts(quay, i, N, E, cp, sp)
            if contacts:
                kind_, d, x, y = max(contacts, key=lambda q: q[1])
                z[b + 1] = c * nu[0] + s * nu[1] + (x * s - y * c) * nu[2]
        else:
            z[b] = 0.0
        return nu, z

    def stored_energy(self, quay, mode, p, z_face):
        # Quay.outputs asks contact_penetration for the same wall just before
        return quay._hull_stored[quay._hull_cur]

    def contact_penetration(self, quay, i, eta, p):
        quay._hull_cur = i
        N, E, psi = eta[0], eta[1], eta[2]
        cp, sp = math.cos(psi), math.sin(psi)
        deepest = self._contacts(quay, i, N, E, cp, sp)[3]      # the deepest in-segment vertex
        if deepest is not None:
            return deepest
        # the hull is beyond the segment's ends: report minus its distance to the nearer end
        a, b = quay.walls[i].extent
        return -min(min(abs(sj - a), abs(sj - b)) for sj, pj, x, y in self._points(quay, i, N, E, cp, sp)[0])


def hull_contact_points(quay, eta, nu=(0.0, 0.0, 0.0)):
    """The hull model's contact points at one instant, for plots and reports.

    Returns
    -------
    list of dict
        One per engaged point: ``wall`` (index), ``kind`` ("fender" or "quay"), ``depth`` [m]
        (fender compression, or depth past the solid quay), ``point`` (N, E) [m] of the hull
        point, ``force`` (F_N, F_E) [N] in NED (normal only; >= 0 push), ``s`` along-wall
        coordinate [m].
    """
    model = quay.contact
    if not isinstance(model, HullContact):
        raise ConfigError("quay.model", f"hull_contact_points needs the hull model, got {quay.model!r}")
    N, E, psi = eta
    cp, sp = math.cos(psi), math.sin(psi)
    out = []
    for i, wall in enumerate(quay.walls):
        contacts, c, s, _ = model._contacts(quay, i, N, E, cp, sp)
        cb, sb = math.cos(wall.beta), math.sin(wall.beta)
        for kind, d, x, y in contacts:
            if d <= 0.0:
                continue
            w = c * nu[0] + s * nu[1] + (x * s - y * c) * nu[2]
            if kind == "fender":
                F = quay.spring(d) + quay.damping * w
            else:
                F = quay.quay_stiffness * d + quay.quay_damping * w
            F = max(F, 0.0)
            Pn, Pe = N + x * cp - y * sp, E + x * sp + y * cp
            out.append({"wall": i, "kind": kind, "depth": d, "point": (Pn, Pe),
                        "force": (-F * cb, -F * sb), "s": wall.along(Pn, Pe)})
    return out


HULL = _registry.CONTACT_MODELS.register("hull", HullContact())
