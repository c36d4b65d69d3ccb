"""Figures and an animation of one docking run (thesis section 5.3 style).

Every function takes a :class:`docking.api.RunResult` of any controller (or, through
:func:`trajectory`, any closed loop and solution) and returns a
:class:`matplotlib.figure.Figure` built without pyplot (Agg), so nothing needs a
display::

    from docking.api import run
    from docking import plots
    res = run("s2_unb2_sw1")
    plots.save(plots.plot_overview(res), "overview.png")
    plots.animate(res, "docking.gif")

=====================  ===========================================================  ==========
function               content (thesis figure)                                      axes
=====================  ===========================================================  ==========
plot_positions         N, E, heading against t with the reference, the quay lines,  4
                       and the controller's mode (by name) in a strip (Figs. 5.5,
                       5.6, 5.8, 5.10-5.13)
plot_forces            commanded tau_c against the DP output tau_PID, body axes     3
                       (Figs. 5.7, 5.9)
plot_wind              body-frame wind load against tau_c (Fig. 5.14)               3
plot_topdown           the path seen from above, quay, hull outlines, set-points,   1
                       wind arrow
plot_overview          the four above in a 2 x 2 grid, titled with the verdict      11
animate                GIF seen from above, uniformly resampled in time             -
plot_wind_loads        wind loads against heading at rest (Fig. 5.4)                2
=====================  ===========================================================  ==========

Conventions. NED: N (x) up, E (y) to the right in top-down views, equal aspect.
Forces in body axes (X surge, Y sway, N yaw moment). Positions, forces and the
quay are the numbers the simulation used (``res.loop.physical``, i.e. after any
Froude ``scale``). Mode switches are the instants where ``sup`` changes; they
coincide with the metrics ``berthing_time``, ``unberthing_start`` and
``handover_time``.

Artists that tests (and users) may look up carry a ``gid``: ``"mode_switch"``
(vertical switch markers), ``"wall"`` (one line per quay wall), ``"outline"``
(hull outlines, labelled with their instant), ``"signal:<name>"`` (a plotted
signal; ``<name>`` as in ``res.signals``, with ``[k]`` for a column).
"""

from __future__ import annotations

import math
import re
import textwrap
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .vessel import outline as _hull_outline

__all__ = [
    "plot_positions", "plot_forces", "plot_wind", "plot_topdown", "plot_overview",
    "animate", "save", "mode_switches", "outline_instants", "resample", "MODE_NAMES", "mode_names",
    "trajectory", "plot_wind_loads", "plot_hull_contact",
]


def _method_modes(name):
    from .unberthing import get_method
    return dict(enumerate(get_method(name).mode_names(), start=1))


class _ModeNames(dict):
    """``{method: {sup: name}}`` of the thesis controller, from docking.unberthing (earlier constant)."""

    def __missing__(self, key):
        from .errors import ConfigError
        try:
            return _method_modes(key)
        except ConfigError:
            raise KeyError(key) from None

    def get(self, key, default=None):
        try:
            return self[key]
        except KeyError:
            return default


#: ``{unberthing method: {sup: mode name}}`` for the thesis controller (kept for callers);
#: :func:`mode_names` gives the names of any run's controller.
MODE_NAMES = _ModeNames()


def mode_names(res):
    """``{mode number: name}`` of a run's controller (``res.mode_names``; the thesis's by method)."""
    names = tuple(getattr(res, "mode_names", ()) or getattr(getattr(res, "loop", None), "mode_names", ()) or ())
    if names:
        return dict(enumerate(names, start=1))
    return MODE_NAMES.get(_method(res), {})


class _Trajectory:
    """A closed loop and a solution dressed as a run, for the plots."""

    def __init__(self, loop, solution, scenario=None, metrics=None):
        from . import metrics as _metrics
        self.loop, self.solution = loop, solution
        self.config = loop.config
        self.scenario = scenario or loop.config.get("name", "run")
        self.signals = loop.signals(solution)
        self.metrics = metrics if metrics is not None else _metrics.compute(loop, solution, self.signals)
        self.success, self.failed_criterion, self.failure = _metrics.evaluate(loop, solution, self.metrics,
                                                                              self.signals)
        self.mode_names = tuple(loop.mode_names)


def trajectory(loop, solution, scenario=None):
    """Dress a :class:`docking.closed_loop.ClosedLoop` and any solution of it (e.g. solved with other
    solver options, or cut short) as a run the plotting functions take."""
    return _Trajectory(loop, solution, scenario)
_MODE_COLORS = {1: "#d9e7f5", 2: "#f8e2c8", 3: "#dcefd5", 4: "#e6dcef"}
_AXIS_NAMES = (("X", "surge", "N"), ("Y", "sway", "N"), ("N", "yaw", "N m"))
_SWITCH_STYLE = dict(color="0.35", ls=":", lw=1.0, gid="mode_switch")


# ------------------------------------------------------------------------------------------
# helpers
# ------------------------------------------------------------------------------------------
def _phys(res):
    loop = getattr(res, "loop", None)
    return getattr(loop, "physical", None) or res.config


def _method(res):
    return _phys(res).get("unberthing", {}).get("method", "UNB1")


def mode_switches(res):
    """``[(t, sup_before, sup_after), ...]``: the instants where ``sup`` changes."""
    S = res.signals
    t, sup = np.asarray(S["t"]), np.asarray(S["sup"])
    return [(float(t[k]), int(sup[k - 1]), int(sup[k])) for k in np.flatnonzero(np.diff(sup) != 0) + 1]


def outline_instants(res):
    """``[(label, t), ...]``: the instants at which :func:`plot_topdown` draws the hull.

    Start, berthing switch, departure, hand-over (UNB2) and end, those that happened.
    """
    m = res.metrics
    t = np.asarray(res.signals["t"])
    out = [("start", float(t[0]))]
    for key, label in (("berthing_time", "berthing switch"), ("unberthing_start", "departure"),
                       ("handover_time", "hand-over")):
        v = m.get(key)
        if v is not None and np.isfinite(v):
            out.append((label, float(v)))
    out.append(("end", float(t[-1])))
    return out


def _sample_at(S, t_query):
    """Index of the last sample at or before ``t_query`` (after a jump: the post-jump sample)."""
    t = np.asarray(S["t"])
    k = int(np.searchsorted(t, t_query + 1e-9 * max(1.0, abs(t_query)), side="right")) - 1
    return min(max(k, 0), len(t) - 1)


def _deg(a):
    return np.degrees(np.asarray(a, dtype=float))


def _mark_switches(ax, switches, annotate=False, span=None):
    """Vertical markers at the mode switches; ``annotate``: "a->b" labels, staggered when close."""
    prev, level = -math.inf, 0
    span = max(float(span or 0.0), 1e-9)
    for ts, a, b in switches:
        ax.axvline(ts, **_SWITCH_STYLE)
        if annotate:
            level = level + 1 if ts - prev < 0.05 * span else 0
            prev = ts
            ax.annotate(f"{a}\u2192{b}", xy=(ts, 1.0), xycoords=("data", "axes fraction"),
                        xytext=(2, -2 - 8 * (level % 3)), textcoords="offset points", ha="left",
                        va="top", fontsize=7, color="0.3")


def _wind_onset_line(ax, res, annotate=False):
    w = _phys(res).get("wind", {})
    if w.get("speed", 0.0) > 0 and w.get("onset", 0.0) > 0:
        ax.axvline(w["onset"], color="tab:cyan", ls="-.", lw=0.9, alpha=0.8, gid="wind_onset")
        if annotate:
            ax.annotate("wind on", xy=(w["onset"], 1.0), xycoords=("data", "axes fraction"),
                        xytext=(2, -2), textcoords="offset points", ha="left", va="top",
                        fontsize=7, color="teal")


def _wall_normal(w):
    return np.array([math.cos(w.beta), math.sin(w.beta)])


def _axis_aligned(w, tol=1e-6):
    """0 if the wall is a line N = const, 1 if E = const, None otherwise."""
    c, s = abs(math.cos(w.beta)), abs(math.sin(w.beta))
    if s < tol:
        return 0
    if c < tol:
        return 1
    return None


def _figure(fig, figsize):
    return Figure(figsize=figsize, layout="constrained") if fig is None else fig


def _short(text, width=110):
    """A failure message for a title: no state dump, at most two lines."""
    text = re.sub(r",?\s*x=\[[^\]]*\]?", "", str(text))
    text = re.sub(r"(\d+\.\d{3})\d+", r"\1", text)
    lines = textwrap.wrap(text, width)
    if len(lines) > 2:
        lines = lines[:2]
        lines[1] = lines[1][: width - 4] + " ..."
    return "\n".join(lines)


# ------------------------------------------------------------------------------------------
# time plots
# ------------------------------------------------------------------------------------------
def plot_positions(res, fig=None):
    """N, E and heading against time, with reference, quay lines and the mode strip.

    Parameters
    ----------
    res : docking.api.RunResult
    fig : Figure or SubFigure, optional
        Draw into this (e.g. a sub-figure of :func:`plot_overview`); a new
        ``Figure`` otherwise.

    Returns
    -------
    Figure (or the given fig) with 4 axes: N [m], E [m], heading [deg], mode (ticks named).
    """
    S = res.signals
    t = S["t"]
    phys = _phys(res)
    fig = _figure(fig, (7.5, 7.0))
    axN, axE, axP, axS = fig.subplots(4, 1, sharex=True, gridspec_kw=dict(height_ratios=[3, 3, 3, 1.2]))
    switches = mode_switches(res)
    walls = tuple(getattr(res.loop, "walls", ()))
    d_berth = phys.get("mission", {}).get("berth_switch_distance")
    d_clear = phys.get("unberthing", {}).get("switch_distance")

    for i, (ax, key, name) in enumerate(((axN, "N", "North"), (axE, "E", "East"))):
        ax.plot(t, S[key], color="C0", lw=1.4, label=f"$\\eta_{{{key}}}$ ({name})", gid=f"signal:{key}")
        ax.plot(t, S[key + "_d"], color="C1", ls="--", lw=1.2, label=f"$\\eta_{{{key},d}}$ reference",
                gid=f"signal:{key}_d")
        first_q, first_s = True, True
        for w in walls:
            if _axis_aligned(w) != i:
                continue
            n = _wall_normal(w)[i]
            ax.axhline(w.point[i], color="k", lw=2.0, alpha=0.8, gid="quay_line",
                       label="quay" if first_q else None)
            first_q = False
            marks = sorted({d for d in (d_berth, d_clear) if d})
            for d in marks:
                what = ("berth switch / clearance" if (d == d_berth and d == d_clear) else
                        "berth switch" if d == d_berth else "clearance")
                ax.axhline(w.point[i] - n * d, color="0.5", lw=0.9, ls=(0, (1, 2)),
                           label=f"quay $-$ {d:g} m ({what})" if first_s else None)
            first_s = False
        ax.set_ylabel(f"{key} [m]")
        _mark_switches(ax, switches)
        _wind_onset_line(ax, res)
        ax.legend(loc="best", fontsize=7, framealpha=0.85)
        ax.grid(alpha=0.3)

    axP.plot(t, _deg(S["psi"]), color="C0", lw=1.4, label=r"$\psi$", gid="signal:psi")
    axP.plot(t, _deg(S["psi_d"]), color="C1", ls="--", lw=1.2, label=r"$\psi_d$ reference", gid="signal:psi_d")
    axP.set_ylabel("heading [deg]")
    _mark_switches(axP, switches)
    _wind_onset_line(axP, res)
    axP.legend(loc="best", fontsize=7, framealpha=0.85)
    axP.grid(alpha=0.3)

    sup = S["sup"]
    axS.step(t, sup, where="post", color="k", lw=1.2, gid="signal:sup")
    _mark_switches(axS, switches)
    for ts, a, b in switches:                   # "a->b" in the empty corner right of each step
        axS.annotate(f"{a}\u2192{b}", xy=(ts, 0.5 * (a + b)), xytext=(2, 0), textcoords="offset points",
                     ha="left", va="center", fontsize=7, color="0.3")
    _wind_onset_line(axS, res, annotate=True)
    names = mode_names(res)
    top = max(len(names), int(np.max(sup)) if len(sup) else 1)
    axS.set_ylim(0.5, top + 0.5)
    axS.set_yticks(range(1, top + 1))
    axS.set_yticklabels([names.get(k, str(k)) for k in range(1, top + 1)], fontsize=7)
    axS.set_ylabel("mode")
    axS.set_xlabel("t [s]")
    axS.grid(alpha=0.3)
    axN.set_xlim(t[0], t[-1])
    axN.set_title("Positions (NED) and mode", fontsize=10)
    return fig


def _force_axes(res, fig, pairs, title, figsize):
    """Three stacked body-axis force plots; ``pairs`` = [(signal, label, style), ...]."""
    S = res.signals
    t = S["t"]
    fig = _figure(fig, figsize)
    axes = fig.subplots(3, 1, sharex=True)
    switches = mode_switches(res)
    for k, ax in enumerate(axes):
        sym, dof, unit = _AXIS_NAMES[k]
        for key, label, style in pairs:
            y = _saturated(res, S) if key == "tau_sat" else np.asarray(S[key])
            ax.plot(t, y[:, k], label=label.format(sym=sym), gid=f"signal:{key}[{k}]", **style)
        ax.axhline(0.0, color="0.6", lw=0.6)
        tmax = _tau_max(res)
        if tmax is not None and any(key == "tau_sat" for key, _, _ in pairs):
            for sgn in (1.0, -1.0):
                ax.axhline(sgn * tmax[k], color="k", ls=":", lw=0.8, gid=f"limit:tau_max[{k}]",
                           label=r"$\pm\tau_{max}$" if sgn > 0 else None)
        _mark_switches(ax, switches, annotate=(k == 0), span=t[-1] - t[0])
        _wind_onset_line(ax, res, annotate=(k == 0))
        ax.set_ylabel(f"{sym} ({dof}) [{unit}]")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=7, framealpha=0.85)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_xlim(t[0], t[-1])
    axes[0].set_title(title, fontsize=10)
    return fig


def plot_forces(res, fig=None):
    """Commanded force tau_c against the DP output tau_PID, per body axis (Figs. 5.7, 5.9).

    The commanded force is drawn saturated at the thrust limits ``tau_max`` (dotted lines), what
    the thrusters can be asked for; the unsaturated demand is drawn dotted and labelled as such.

    For a controller other than the thesis's: tau_c against the produced thrust.

    Returns a Figure (or the given fig) with 3 axes: X [N], Y [N], N [N m].
    """
    if not _is_thesis(res):     # another controller has no DP output: the thrust it produced instead
        pairs = [("tau_c", r"$\tau_{{c,{sym}}}$ commanded", dict(color="C0", lw=1.4)),
                 ("tau", r"$\tau_{{{sym}}}$ produced (saturated, lagged)", dict(color="C3", ls="--", lw=1.2))]
        return _force_axes(res, fig, pairs, "Commanded vs produced thrust (body)", (7.5, 6.5))
    pairs = [("tau_sat", r"$\tau_{{c,{sym}}}$ commanded, saturated at $\tau_{{max}}$", dict(color="C0", lw=1.4)),
             ("tau_c", r"$\tau_{{c,{sym}}}$ demand before saturation (not produced)",
              dict(color="C0", ls=":", lw=0.9, alpha=0.7)),
             ("tau_pid", r"$\tau_{{PID,{sym}}}$ DP output", dict(color="C3", ls="--", lw=1.2))]
    return _force_axes(res, fig, pairs, "Commanded force (saturated; the demand dotted) vs DP output (body)",
                       (7.5, 6.5))


def _tau_max(res):
    plant = getattr(getattr(res, "loop", None), "plant", None)
    tm = getattr(plant, "tau_max", None)
    return None if tm is None else np.asarray(tm, float)


def _saturated(res, S):
    """The commanded force clipped at the thrust limits (what the thrusters are asked to produce)."""
    tm = _tau_max(res)
    tc = np.asarray(S["tau_c"], float)
    return tc if tm is None else np.clip(tc, -tm, tm)


def _is_thesis(res):
    spec = getattr(getattr(res, "loop", None), "controller_spec", None)
    return spec is None or spec.name == "thesis"


def plot_wind(res, fig=None):
    """Body-frame wind load against the commanded force, per axis (Fig. 5.14).

    Returns a Figure (or the given fig) with 3 axes: X [N], Y [N], N [N m].
    """
    w = _phys(res).get("wind", {})
    title = "Wind load vs commanded force (body)"
    if w.get("speed", 0.0) > 0:
        title += f": {w['speed']:g} m/s from {w['direction_from']:g}\u00b0"
        if w.get("onset", 0.0) > 0:
            title += f", on at t = {w['onset']:g} s"
    else:
        title += ": no wind"
    pairs = [("tau_c", r"$\tau_{{c,{sym}}}$ commanded", dict(color="C0", lw=1.4)),
             ("tau_wind", r"$F_{{wind,{sym}}}$ wind load", dict(color="tab:cyan", lw=1.4))]
    return _force_axes(res, fig, pairs, title, (7.5, 6.5))


# ------------------------------------------------------------------------------------------
# top-down
# ------------------------------------------------------------------------------------------
def _hull_ne(hull, N, E, psi):
    """Body-frame polygon (x fwd, y stbd) at pose -> (E, N) arrays for plotting."""
    c, s = math.cos(psi), math.sin(psi)
    n = N + c * hull[:, 0] - s * hull[:, 1]
    e = E + s * hull[:, 0] + c * hull[:, 1]
    return e, n


def _clip_halfplane(poly, a, b):
    """Sutherland-Hodgman: keep the part of polygon ``poly`` (K,2) where a.x <= b."""
    out = []
    K = len(poly)
    for i in range(K):
        p, q = poly[i], poly[(i + 1) % K]
        fp, fq = a @ p - b, a @ q - b
        if fp <= 0:
            out.append(p)
        if fp * fq < 0:
            out.append(p + (q - p) * (fp / (fp - fq)))
    return np.array(out) if out else np.zeros((0, 2))


def _view_box(res, margin=None):
    """(N0, N1, E0, E1) covering the path, set-points and the quay corner."""
    S = res.signals
    vessel = getattr(res.loop, "vessel", None)
    L = float(getattr(vessel, "L_oa", 1.0))
    margin = 0.8 * L if margin is None else margin
    Ns = [np.min(S["N"]), np.max(S["N"])]
    Es = [np.min(S["E"]), np.max(S["E"])]
    if np.isfinite(S["N_d"]).any():              # a controller without a reference has NaN here
        Ns += [np.nanmin(S["N_d"]), np.nanmax(S["N_d"])]
        Es += [np.nanmin(S["E_d"]), np.nanmax(S["E_d"])]
    m = _phys(res).get("mission", {})
    for key in ("berth", "final"):
        if key in m:
            Ns.append(m[key][0])
            Es.append(m[key][1])
    for w in getattr(res.loop, "walls", ()):
        Ns.append(w.point[0])
        Es.append(w.point[1])
    return min(Ns) - margin, max(Ns) + margin, min(Es) - margin, max(Es) + margin


def _draw_quay(ax, walls, box):
    """Hatched quay (the union of the walls' far sides) and one thick line per wall.

    The free water is where every wall's penetration is <= 0; each wall is drawn
    along the part of its line that borders the free water.
    """
    N0, N1, E0, E1 = box
    rect = np.array([[N0, E0], [N0, E1], [N1, E1], [N1, E0]], dtype=float)
    lines = []
    for i, w in enumerate(walls):
        n = _wall_normal(w)
        p = np.asarray(w.point, dtype=float)
        quay = _clip_halfplane(rect, -n, -(n @ p))          # n.(x - p) >= 0
        if len(quay) >= 3:
            ax.fill(quay[:, 1], quay[:, 0], facecolor="0.88", edgecolor="0.45", hatch="///", lw=0.0,
                    zorder=0.5, label="quay" if i == 0 else None)
        d = np.array([-n[1], n[0]])                           # along the wall
        lo, hi = -1e9, 1e9
        for j, v in enumerate(walls):                         # stay outside the other quays
            if j == i:
                continue
            nv, pv = _wall_normal(v), np.asarray(v.point, dtype=float)
            a, c = nv @ d, nv @ (p - pv)                      # penetration(s) = c + a s <= 0
            if abs(a) < 1e-12:
                if c > 0:
                    lo, hi = 1.0, 0.0
            elif a > 0:
                hi = min(hi, -c / a)
            else:
                lo = max(lo, -c / a)
        for k in range(2):                                    # and inside the box
            if abs(d[k]) > 1e-12:
                s0, s1 = sorted(((box[2 * k] - p[k]) / d[k], (box[2 * k + 1] - p[k]) / d[k]))
                lo, hi = max(lo, s0), min(hi, s1)
            elif not box[2 * k] <= p[k] <= box[2 * k + 1]:
                lo, hi = 1.0, 0.0
        if hi < lo:                                           # wall hidden inside another quay
            lo = hi = 0.0
        seg = np.array([p + lo * d, p + hi * d])
        (ln,) = ax.plot(seg[:, 1], seg[:, 0], color="k", lw=3.0, solid_capstyle="butt", zorder=3,
                        gid="wall", label=None)
        lines.append(ln)
    return lines


_CORNERS = {(0, 0): "lower left", (1, 0): "lower right", (0, 1): "upper left", (1, 1): "upper right"}


def _free_corners(res, box, pad=None):
    """The view's corners ((x, y) in axes fraction), the farthest from the path first."""
    S = res.signals
    N0, N1, E0, E1 = box
    pad = 0.5 * float(getattr(res.loop.vessel, "L_oa", 1.0)) if pad is None else pad
    n = np.r_[S["N"], S["N_d"]]
    e = np.r_[S["E"], S["E_d"]]
    score = {}
    for (cx, cy) in _CORNERS:
        ce, cn = (E0, E1)[cx], (N0, N1)[cy]
        score[(cx, cy)] = float(np.min(np.hypot((e - ce) / (E1 - E0), (n - cn) / (N1 - N0))))
    return sorted(_CORNERS, key=lambda c: -score[c])


def _wind_arrow(ax, res, corner=(0, 0), length=32):
    """Arrow pointing where the wind blows TO (from-direction + 180 deg), near ``corner`` of the axes."""
    w = _phys(res).get("wind", {})
    if not w.get("speed", 0.0) > 0:
        return None
    right = corner[0] == 1
    xy = (0.9 if right else 0.1, 0.14 if corner[1] == 0 else 0.84)
    to = math.radians(w["direction_from"] + 180.0)
    dN, dE = math.cos(to), math.sin(to)
    txt = f"wind {w['speed']:g} m/s\nfrom {w['direction_from']:g}\u00b0"
    if w.get("onset", 0.0) > 0:
        txt += f", t \u2265 {w['onset']:g} s"
    ann = ax.annotate("", xy=xy, xycoords="axes fraction",
                      xytext=(-dE * length, -dN * length), textcoords="offset points",
                      arrowprops=dict(arrowstyle="-|>", color="tab:cyan", lw=2.2, mutation_scale=14),
                      zorder=6, gid="wind_arrow")
    dx = (length * 0.45 + 4) * (-1 if right else 1)
    lab = ax.annotate(txt, xy=xy, xycoords="axes fraction", xytext=(dx, -6),
                      textcoords="offset points", fontsize=7, color="teal", va="center",
                      ha="right" if right else "left",
                      zorder=6, bbox=dict(facecolor="white", alpha=0.8, edgecolor="none", pad=1.0))
    return ann, lab


def _setpoint(ax, pose, color, label, L):
    N, E, psi_deg = pose
    psi = math.radians(psi_deg)
    ax.plot([E], [N], marker="X", ms=9, color=color, ls="none", zorder=5, label=label,
            gid="setpoint")
    ax.plot([E, E + 0.35 * L * math.sin(psi)], [N, N + 0.35 * L * math.cos(psi)], color=color, lw=1.5,
            zorder=5)


def _frame_topdown(ax, box):
    """Limits, equal aspect, labels and grid of a top-down (E right, N up) axes; box = (N0, N1, E0, E1)."""
    ax.set_xlim(box[2], box[3])
    ax.set_ylim(box[0], box[1])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("E [m]")
    ax.set_ylabel("N [m]")
    ax.grid(alpha=0.3)


def plot_topdown(res, fig=None, ax=None):
    """The path from above: quay, hull outlines at :func:`outline_instants`, set-points, wind.

    E on the horizontal axis, N vertical, equal aspect. Returns a Figure (or the
    given fig) with 1 axes.
    """
    S = res.signals
    phys = _phys(res)
    if ax is None:
        fig = _figure(fig, (6.5, 6.0))
        ax = fig.subplots(1, 1)
    vessel = res.loop.vessel
    hull = _hull_outline(vessel)
    L = float(vessel.L_oa)
    box = _view_box(res)
    walls = tuple(res.loop.walls)
    _draw_quay(ax, walls, box)
    ax.plot(S["E_d"], S["N_d"], color="C1", ls="--", lw=1.0, label="reference", zorder=2)
    ax.plot(S["E"], S["N"], color="C0", lw=1.5, label="path (reference point)", zorder=2.5,
            gid="signal:path")
    colors = ["0.3", "C2", "C3", "C4", "C5", "C8"]
    for k, (label, tk) in enumerate(outline_instants(res)):
        i = _sample_at(S, tk)
        e, n = _hull_ne(hull, S["N"][i], S["E"][i], S["psi"][i])
        ax.plot(e, n, color=colors[k % len(colors)], lw=1.3, zorder=4, gid="outline",
                label=f"{label}, t = {tk:.0f} s")
        ax.plot([S["E"][i]], [S["N"][i]], "o", ms=3, color=colors[k % len(colors)], zorder=4)
    m = phys.get("mission", {})
    if "berth" in m:
        _setpoint(ax, m["berth"], "tab:orange", "berth set-point", L)
    if "final" in m:
        _setpoint(ax, m["final"], "C6", "final set-point", L)
    corners = _free_corners(res, box)
    _wind_arrow(ax, res, corner=corners[1])
    _frame_topdown(ax, box)
    ax.legend(loc=_CORNERS[corners[0]], fontsize=7, framealpha=0.9)
    ax.set_title("Seen from above (N up, E right)", fontsize=10)
    return ax.figure if fig is None else fig


# ------------------------------------------------------------------------------------------
# overview
# ------------------------------------------------------------------------------------------
def _verdict(res):
    if res.success:
        head = "SUCCESS"
    else:
        head = "FAILED: " + _short(res.failure or res.failed_criterion or "unknown")
    m = res.metrics
    bits = []
    for key, label, unit, fmt in (("berthing_time", "berthed", "s", ".1f"),
                                  ("first_contact_time", "contact", "s", ".1f"),
                                  ("max_bounce", "bounce", "m", ".3f"),
                                  ("unberthing_start", "departed", "s", ".1f"),
                                  ("handover_time", "hand-over", "s", ".1f"),
                                  ("clear_time", "clear", "s", ".1f"),
                                  ("final_pose_error", "final error", "m", ".3f")):
        v = m.get(key)
        if v is not None and np.isfinite(v):
            bits.append(f"{label} {v:{fmt}} {unit}")
    if m.get("recontact"):
        bits.append("RE-CONTACT")
    return head, ", ".join(bits)


def plot_overview(res):
    """Positions, forces, wind and the top-down view in one 2 x 2 figure (``docking run --plot``).

    Titled with the scenario name, description, verdict and key metrics.
    Returns a Figure with 11 axes (4 + 3 + 3 + 1).
    """
    fig = Figure(figsize=(16, 12), layout="constrained")
    sf = fig.subfigures(2, 2, wspace=0.02, hspace=0.02, width_ratios=[1.1, 1.0])
    plot_positions(res, fig=sf[0, 0])
    plot_topdown(res, fig=sf[0, 1])
    plot_forces(res, fig=sf[1, 0])
    plot_wind(res, fig=sf[1, 1])
    head, bits = _verdict(res)
    desc = res.config.get("description", "")
    title = f"{res.scenario}" + (f": {desc}" if desc else "")
    fig.suptitle(f"{title}\n{head}" + (f"\n{bits}" if bits else ""), fontsize=12,
                 color="k" if res.success else "firebrick")
    return fig


def save(fig, path, dpi=100):
    """Save ``fig`` to ``path`` (format from the suffix), creating the directory. Returns the Path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path


# ------------------------------------------------------------------------------------------
# animation
# ------------------------------------------------------------------------------------------
def resample(res, n):
    """Signals on ``n`` uniform times from start to end.

    At a jump (two samples at one t) the last sample counts. Continuous signals
    are linearly interpolated (heading unwrapped first); ``sup`` and ``j`` hold
    the last value at or before each time.

    Returns
    -------
    dict with "t", "N", "E", "psi", "N_d", "E_d", "psi_d", "sup", "j".
    """
    S = res.signals
    t = np.asarray(S["t"], dtype=float)
    keep = np.r_[np.flatnonzero(np.diff(t) > 0), len(t) - 1]     # last sample at each distinct t
    tu = t[keep]
    tq = np.linspace(tu[0], tu[-1], max(int(n), 2))
    out = {"t": tq}
    for key in ("N", "E", "N_d", "E_d"):
        out[key] = np.interp(tq, tu, np.asarray(S[key], dtype=float)[keep])
    for key in ("psi", "psi_d"):
        out[key] = np.interp(tq, tu, np.unwrap(np.asarray(S[key], dtype=float)[keep]))
    idx = np.clip(np.searchsorted(tu, tq, side="right") - 1, 0, len(tu) - 1)
    for key in ("sup", "j"):
        out[key] = np.asarray(S[key])[keep][idx]
    return out


def animate(res, path, fps=10, duration_s=12.0, max_frames=150, dpi=100, figsize=(6.0, 5.0), colors=128):
    """Write a GIF of the run seen from above.

    The vessel outline moves along the path (uniform time resampling, see
    :func:`resample`), with the quay, the reference pose (dashed outline), the
    wind arrow once the wind is on, and the time and current mode as text.

    Parameters
    ----------
    res : docking.api.RunResult
    path : str or Path
        Output ``.gif``.
    fps : float
        Frames per second of the GIF.
    duration_s : float
        Length of the GIF; frames = min(max_frames, fps * duration_s).
    max_frames, dpi, figsize, colors
        Keep the file small (default <= 150 frames at 100 dpi, one palette of <= 255 colours,
        unchanged pixels transparent).

    Returns
    -------
    Path of the written file.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    nframes = int(max(2, min(max_frames, round(fps * duration_s))))
    R = resample(res, nframes)
    S = res.signals
    phys = _phys(res)
    vessel = res.loop.vessel
    hull = _hull_outline(vessel)
    L = float(vessel.L_oa)
    names = mode_names(res)
    w = phys.get("wind", {})
    wind_on = w.get("speed", 0.0) > 0
    onset = float(w.get("onset", 0.0)) if wind_on else math.inf

    fig = Figure(figsize=figsize, layout="constrained")
    ax = fig.subplots(1, 1)
    box = _view_box(res)
    _draw_quay(ax, tuple(res.loop.walls), box)
    ax.plot(S["E"], S["N"], color="0.75", lw=0.8)
    m = phys.get("mission", {})
    if "final" in m:
        _setpoint(ax, m["final"], "C6", "final set-point", L)
    trail, = ax.plot([], [], color="C0", lw=1.5, label="path")
    ref_hull, = ax.plot([], [], color="C1", ls="--", lw=1.0, label="reference pose")
    hull_line, = ax.plot([], [], color="k", lw=1.6, label="vessel", zorder=5)
    hull_fill = ax.fill([0], [0], color="0.3", alpha=0.35, zorder=4)[0]
    ref_pt, = ax.plot([], [], "o", color="k", ms=3, zorder=6)
    corners = _free_corners(res, box)
    cx, cy = corners[0]
    info = ax.text(0.02 + 0.96 * cx, 0.02 + 0.96 * cy, "", transform=ax.transAxes, ha=("left", "right")[cx],
                   va=("bottom", "top")[cy], fontsize=8,
                   family="monospace", bbox=dict(facecolor="white", alpha=0.85, edgecolor="0.7"), zorder=7)
    arrow = _wind_arrow(ax, res, corner=corners[2])
    _frame_topdown(ax, box)
    ax.legend(loc=_CORNERS[corners[1]], fontsize=7, framealpha=0.9)
    ax.set_title(f"{res.scenario}: " + ("success" if res.success else "failed"), fontsize=10)

    t_all = np.asarray(S["t"])
    dynamic = [trail, ref_hull, hull_fill, hull_line, ref_pt, info] + list(arrow or ())
    for a in dynamic:
        a.set_animated(True)               # left out of the background, drawn per frame (blitting)
    canvas = FigureCanvasAgg(fig)
    fig.set_dpi(dpi)
    canvas.draw()
    fig.set_layout_engine("none")
    background = canvas.copy_from_bbox(fig.bbox)

    def grab():
        img = Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
        return img.convert("RGB")

    def update(k):
        tk = R["t"][k]
        e, n = _hull_ne(hull, R["N"][k], R["E"][k], R["psi"][k])
        hull_line.set_data(e, n)
        hull_fill.set_xy(np.column_stack([e, n]))
        er, nr = _hull_ne(hull, R["N_d"][k], R["E_d"][k], R["psi_d"][k])
        ref_hull.set_data(er, nr)
        ref_pt.set_data([R["E"][k]], [R["N"][k]])
        upto = np.searchsorted(t_all, tk, side="right")
        trail.set_data(S["E"][:upto], S["N"][:upto])
        sup = int(R["sup"][k])
        info.set_text(f"t = {tk:6.1f} s\nmode {sup}: {names.get(sup, '')}\n"
                      f"\u03c8 = {math.degrees(R['psi'][k]):6.1f}\u00b0")
        canvas.restore_region(background)
        for a in dynamic:
            if tk < onset and any(a is b for b in (arrow or ())):
                continue
            ax.draw_artist(a)

    update(nframes - 1)                    # one palette for all frames, from the last (fullest) one
    palette = grab().quantize(colors=min(int(colors), 255), method=Image.Quantize.MEDIANCUT,
                              dither=Image.Dither.NONE)
    pal = palette.getpalette()
    clear = 255                            # palette index kept free: "unchanged since the last frame"
    frames, prev = [], None
    for k in range(nframes):
        update(k)
        idx = np.asarray(grab().quantize(palette=palette, dither=Image.Dither.NONE))
        out = idx.copy()
        if prev is not None:                 # unchanged pixels transparent: tiny frames for LZW
            out[idx == prev] = clear
        prev = idx
        im = Image.fromarray(out)             # "L"; putpalette makes it "P"
        im.putpalette(pal)
        frames.append(im)
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=int(round(1000 / fps)),
                   loop=0, optimize=False, disposal=1, transparency=clear)
    return path


# ------------------------------------------------------------------------------------------
# wind loads (moved from docking.wind)
# ------------------------------------------------------------------------------------------
def plot_wind_loads(path="docs/figures/wind_loads.png", windage=None, speed=2.7, direction_from=180.0, n=721):
    """Wind loads against heading at rest, like the thesis's Figure 5.4.

    Parameters
    ----------
    path : str or path-like or None
        Where to save the PNG (None: do not save).
    windage : docking.wind.WindageParams, optional
        Default: :data:`docking.wind.CS3_WINDAGE`.
    speed : float
        Wind speed, m/s (thesis: U10 = 2.7 m/s).
    direction_from : float
        Degrees (thesis: 180, from the south).
    n : int
        Headings on [0, 2 pi].

    Returns
    -------
    matplotlib.figure.Figure
    """
    from .wind import CS3_WINDAGE, WindParams, wind_load

    windage = CS3_WINDAGE if windage is None else windage
    beta = WindParams(speed=speed, direction_from=direction_from, scale=1.0).beta_w
    psi = np.linspace(0.0, 2.0 * math.pi, n)
    L = np.array([wind_load(speed, beta, p, 0.0, 0.0, windage) for p in psi])
    fig = Figure(figsize=(8, 6.5))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    ax1.plot(psi, L[:, 0], label=r"$X$ (surge)")
    ax1.plot(psi, L[:, 1], label=r"$Y$ (sway)")
    marks = np.array([0.5, 1.0, 1.5, 2.0]) * math.pi
    Lm = np.array([wind_load(speed, beta, p, 0.0, 0.0, windage) for p in marks])
    ax1.plot(marks, Lm[:, 0], "o", mfc="none", color="C0")
    ax1.plot(marks, Lm[:, 1], "o", mfc="none", color="C1")
    ax1.axhline(0.0, color="k", lw=0.5)
    ax1.set_ylabel("force, N (body frame)")
    ax1.legend(loc="lower right")
    ax1.grid(True, alpha=0.3)
    ax1.set_title(
        f"Wind loads on {windage.name or 'vessel'} at rest: U = {speed:g} m/s from {direction_from:g}°"
        f" (Blendermann PSV, A_Fw = {windage.A_Fw:.3f} m², A_Lw = {windage.A_Lw:.3f} m²)",
        fontsize=9,
    )
    ax2.plot(psi, L[:, 2], color="C2", label=r"$N$ (yaw)")
    ax2.axhline(0.0, color="k", lw=0.5)
    ax2.set_ylabel("moment, N m")
    ax2.set_xlabel(r"heading $\psi$, rad")
    ax2.set_xticks(marks.tolist() + [0.0])
    ax2.set_xticklabels([r"$\pi/2$", r"$\pi$", r"$3\pi/2$", r"$2\pi$", "0"])
    ax2.legend(loc="upper left")
    ax2.grid(True, alpha=0.3)
    fig.tight_layout()
    if path is not None:
        import os

        d = os.path.dirname(os.fspath(path))
        if d:
            os.makedirs(d, exist_ok=True)
        fig.savefig(path, dpi=120)
    return fig


# ------------------------------------------------------------------------------------------
# hull contact (quay.model = "hull")
# ------------------------------------------------------------------------------------------
def plot_hull_contact(res, times=None, fig=None, force_scale=None):
    """A hull-contact berthing from above, and its contact force and fender compression.

    Left: the quay (fender line and solid face, finite walls), the fenders, the hull outline at
    ``times`` (default: 4 s before first contact, first contact, deepest compression, and 10 s
    after) and the normal contact force of each engaged fender drawn as an arrow at its hull
    point (``force_scale`` m per N; default: the peak force is 0.15 L_oa long). Right: total
    contact force [N] and the hull's penetration past the fender line [mm] against time.

    ``res`` is a :class:`docking.Result` of a run with ``quay.model = "hull"``.
    """
    from .contact.hull import hull_contact_points
    quay = res.loop.plant.quay
    if quay.model != "hull":
        raise ValueError(f"plot_hull_contact needs a run with quay.model = 'hull', got {quay.model!r}")
    S = res.signals
    t = np.asarray(S["t"])
    pen = np.asarray(S["penetration"]).max(axis=1)
    eta = np.column_stack([S["N"], S["E"], S["psi"]])
    nu = np.column_stack([S["u"], S["v"], S["r"]])
    force = np.array([sum(math.hypot(*p["force"]) for p in hull_contact_points(quay, e, v))
                      for e, v in zip(eta, nu)])
    if times is None:
        hit = np.nonzero(pen > 0)[0]
        if len(hit) == 0:
            raise ValueError("the hull never touches the quay in this run")
        t0 = t[hit[0]]
        kmax = int(np.argmax(pen))
        times = [t0 - 4.0, t0, t[kmax], t[kmax] + 10.0]
    fig = _figure(fig, (12.0, 5.2))
    ax, ax2 = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    L = quay.vessel.L_oa
    peak = max(float(force.max()), 1e-12)
    scale = 0.15 * L / peak if force_scale is None else force_scale
    # one hull per sample (a time past the end, or two times nearest one sample, draw it once)
    ks = list(dict.fromkeys(int(np.argmin(np.abs(t - tq))) for tq in times))
    Ns = eta[ks, 0]
    Es = eta[ks, 1]
    box = (Ns.min() - 0.5 * L, Ns.max() + 0.5 * L, Es.min() - 0.8 * L, Es.max() + 0.8 * L)
    h = quay.fender_projection
    for i, w in enumerate(quay.walls):
        n = np.array([math.cos(w.beta), math.sin(w.beta)])
        tt = np.array([-n[1], n[0]])
        p0 = np.asarray(w.point, float)
        a, b = (max(w.extent[0], -1e3), min(w.extent[1], 1e3))
        ends = [p0 + a * tt, p0 + b * tt]
        face = [e + h * n for e in ends]
        back = [e + (h + 0.25 * L) * n for e in ends]
        poly = np.array([face[0], face[1], back[1], back[0]])
        ax.fill(poly[:, 1], poly[:, 0], facecolor="0.88", edgecolor="0.45", hatch="///", lw=0.5,
                label="quay (solid face)" if i == 0 else None)
        ax.plot([ends[0][1], ends[1][1]], [ends[0][0], ends[1][0]], color="0.2", lw=0.8, ls="--",
                label="fender line" if i == 0 else None)
        for sf in quay.contact._fender_positions(quay, i, a, b):
            c0 = p0 + sf * tt
            wdt = 0.02 * L
            r = np.array([c0 - wdt * tt, c0 + wdt * tt, c0 + wdt * tt + h * n, c0 - wdt * tt + h * n])
            ax.fill(r[:, 1], r[:, 0], color="k", lw=0, label="fenders" if (i == 0 and sf == quay.contact.
                    _fender_positions(quay, i, a, b)[0]) else None)
    hull = _hull_outline(quay.vessel)
    colors = ["tab:blue", "tab:orange", "tab:red", "tab:green", "tab:purple", "tab:brown"]
    for j, k in enumerate(ks):
        col = colors[j % len(colors)]
        e, nn = _hull_ne(hull, *eta[k])
        ax.plot(e, nn, color=col, lw=1.2, label=f"t = {t[k]:.1f} s")
        for p in hull_contact_points(quay, eta[k], nu[k]):
            (pn, pe), (fn, fe) = p["point"], p["force"]
            if fn == fe == 0.0:
                continue
            ax.annotate("", xy=(pe + fe * scale, pn + fn * scale), xytext=(pe, pn),
                        arrowprops=dict(arrowstyle="->", color=col, lw=1.5))
    ax.plot(S["E"], S["N"], color="0.5", lw=0.6, label="path")
    _frame_topdown(ax, box)
    ax.set_title(f"hull contact: arrows = contact force ({1 / scale:.3g} N per m)", fontsize=10)
    ax.legend(fontsize=7, loc="lower left")
    ax2.plot(t, force, color="tab:red", label="contact force [N]")
    ax2.set_xlabel("t [s]")
    ax2.set_ylabel("contact force [N]", color="tab:red")
    ax3 = ax2.twinx()
    ax3.plot(t, 1e3 * pen, color="tab:blue", label="hull past fender line [mm]")
    ax3.axhline(1e3 * h, color="0.4", ls=":", lw=0.8)
    ax3.set_ylabel("hull past the fender line [mm]", color="tab:blue")
    hit = np.nonzero(pen > 0)[0]
    if len(hit):
        ax2.set_xlim(t[hit[0]] - 5.0, min(t[-1], t[hit[0]] + 40.0))
    ax3.set_ylim(-0.3 * 1e3 * h, 1.15 * 1e3 * h)
    ax3.text(ax2.get_xlim()[0], 1e3 * h, " solid quay face", fontsize=7, va="bottom")
    ax2.grid(alpha=0.3)
    ax2.set_title("contact force and fender compression", fontsize=10)
    fig.tight_layout()
    return fig
