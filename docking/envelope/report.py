"""Envelope results and their outputs: rows, CSV, Markdown, the rose."""

from __future__ import annotations

import csv
import io
import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from .operations import OPERATIONS


@dataclass
class EnvelopeRow:
    """One (method, direction) of an envelope. Speeds in the scenario's written units (m/s)."""

    method: str
    direction_from: float
    speed: float | None            # largest speed known to succeed (None: fails at lo)
    first_fail: float | None       # smallest speed known to fail (None: succeeds at hi)
    status: str                    # "bracketed" | "above_range" | "below_range"
    limited_by: str | None         # criterion failed at first_fail (most frequent over seeds)
    failure: str | None            # its text, from one failed run
    fraction_at_speed: float | None = None
    fraction_at_fail: float | None = None
    quasi_static: float | None = None
    quasi_static_limit: str | None = None
    violations: list = field(default_factory=list)   # [(speed, fraction, criterion)] below `speed`
    runs: int = 0


@dataclass
class EnvelopeResult:
    """What :func:`docking.envelope.envelope` found: per (method, direction) an
    :class:`EnvelopeRow` (largest succeeding speed, first failing one, the limiting criterion), the
    quasi-static balance beside it, and the runs it took."""

    operation: str
    base: str
    directions: list
    methods: list                  # labels
    speeds: tuple
    tol: float
    seeds: list | None
    quantile: float
    rows: list
    runs_total: int = 0            # distinct runs the envelope used
    runs_executed: int = 0         # of which run by this call (the rest came from the db)
    rounds: int = 0
    wall_time_s: float = 0.0
    full_scale_factor: float = 1.0     # x this = full-scale U10
    db: str = ""

    def row(self, method, direction):
        """The :class:`EnvelopeRow` of ``method`` (its label) at ``direction`` (deg, the wind's
        "from"; an angle a whole turn away names the same direction); KeyError saying what there is."""
        try:
            d = float(direction)
        except (TypeError, ValueError):
            raise KeyError(f"direction must be a number of degrees, got {direction!r}") from None
        for r in self.rows:
            if r.method == method and abs(math.remainder(r.direction_from - d, 360.0)) < 1e-9:
                return r
        methods = list(dict.fromkeys(r.method for r in self.rows))
        if method not in methods:
            raise KeyError(f"no method {method!r} in this envelope; methods: {', '.join(methods)}")
        raise KeyError(f"no direction {d:g} deg in this envelope; directions: "
                       f"{', '.join(f'{x:g}' for x in self.directions)}")

    def speeds_of(self, method):
        """The largest speed that succeeds per direction, in :attr:`directions` order."""
        return [self.row(method, d).speed for d in self.directions]

    @property
    def violations(self):
        """``(method, direction, (speed, success fraction, failed criterion))`` of every
        monotonicity check that failed."""
        return [(r.method, r.direction_from, v) for r in self.rows for v in r.violations]

    def comparisons(self):
        """Adaptive reset against each fixed UNB1 reset: per direction better / same / worse (by > tol)."""
        ad = [m for m in self.methods if m.upper().startswith("UNB1:ADAPTIVE")]
        fixed = [m for m in self.methods if m.upper().startswith("UNB1:") and m not in ad]
        out = []
        for a in ad:
            for f in fixed:
                c = Counter()
                for d in self.directions:
                    va, vf = self.row(a, d).speed or 0.0, self.row(f, d).speed or 0.0
                    c["better" if va > vf + self.tol else "worse" if va < vf - self.tol else "same"] += 1
                wa = min(v or 0.0 for v in self.speeds_of(a))
                wf = min(v or 0.0 for v in self.speeds_of(f))
                out.append((a, f, c["better"], c["same"], c["worse"], wa, wf))
        return out

    # -- output --------------------------------------------------------------------------
    CSV_FIELDS = ("operation", "method", "direction_from_deg", "u10_max", "u10_first_fail", "status",
                  "limited_by", "failure", "u10_max_full_scale", "quasi_static_u10", "quasi_static_limit",
                  "success_fraction_at_max", "success_fraction_at_fail", "monotonicity_violations", "runs")

    def to_csv(self, path=None):
        """One CSV row per (method, direction), written to ``path`` if given; returns the text."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.CSV_FIELDS)
        for r in self.rows:
            w.writerow([self.operation, r.method, f"{r.direction_from:g}", _g(r.speed), _g(r.first_fail),
                        r.status, r.limited_by or "", r.failure or "",
                        _g(None if r.speed is None else r.speed * self.full_scale_factor),
                        _g(r.quasi_static), r.quasi_static_limit or "", _g(r.fraction_at_speed),
                        _g(r.fraction_at_fail),
                        ";".join(f"{v:g}:{fr:.2f}:{c}" for v, fr, c in r.violations), r.runs])
        text = buf.getvalue()
        if path is not None:
            Path(path).write_text(text)
        return text

    def _direction_table(self, cell, align):
        """Markdown rows of a direction x method table, one ``cell(row)`` each, and a blank line."""
        out = ["| from (deg) | " + " | ".join(f"`{m}`" for m in self.methods) + " |",
               "|---:|" + align * len(self.methods)]
        for d in self.directions:
            out.append(f"| {d:g} | " + " | ".join(cell(self.row(m, d)) for m in self.methods) + " |")
        out.append("")
        return out

    def to_markdown(self, path=None):
        """The envelope as a Markdown table per method, written to ``path`` if given; returns the text."""
        L = []
        op = OPERATIONS.get(self.operation)
        L.append(f"# {self.operation.capitalize()} envelope of `{self.base}`\n")
        L.append(f"Success: {op.description if op else self.operation}.\n")
        gust = (f"gusts (NORSOK), success = at least {self.quantile:.0%} of {len(self.seeds)} seeds"
                if self.seeds else "mean wind, no gusts")
        L.append(f"Largest U10 (m/s, scenario scale; x {self.full_scale_factor:.3g} = full scale) that "
                 f"succeeds, by bisection on [{self.speeds[0]:g}, {self.speeds[1]:g}] to {self.tol:g} m/s, "
                 f"{gust}. Cell: time-domain / quasi-static (force balance). `>=` succeeds at the top of "
                 f"the range, `<` fails at the bottom. {self.runs_total} runs ({self.runs_executed} new), "
                 f"{self.rounds} rounds.\n")
        top = 3 * self.speeds[1]
        L += self._direction_table(lambda r: f"{_cell(r)} / {_g(r.quasi_static, 2, top=top)}", "---:|")
        L.append("Criterion failed at the first failing speed (time domain) / balance that fails (quasi-static):\n")
        L += self._direction_table(lambda r: f"{r.limited_by or '-'} / {r.quasi_static_limit or '-'}", "---|")
        L.append("| method | worst direction (deg) | worst U10 | mean U10 | quasi-static worst | "
                 "monotonicity violations |")
        L.append("|---|---:|---:|---:|---:|---:|")
        for m in self.methods:
            rs = [self.row(m, d) for d in self.directions]
            vals = [r.speed or 0.0 for r in rs]
            k = int(np.argmin(vals))
            qs = [r.quasi_static for r in rs if r.quasi_static is not None]
            L.append(f"| `{m}` | {rs[k].direction_from:g} | {_cell(rs[k])} | {np.mean(vals):.2f} | "
                     f"{_g(min(qs), 2) if qs else '-'} | {sum(len(r.violations) for r in rs)} |")
        L.append("")
        for a, f, b, s, w, wa, wf in self.comparisons():
            L.append(f"- `{a}` against `{f}`: better in {b}, same (within {self.tol:g} m/s) in {s}, worse in "
                     f"{w} of {len(self.directions)} directions; worst direction {wa:.2f} vs {wf:.2f} m/s.")
        viol = self.violations
        if viol:
            L.append("")
            L.append("Monotonicity violations (a failure below the envelope speed):")
            for m, d, (v, fr, c) in viol:
                L.append(f"- `{m}` from {d:g} deg: fails at {v:g} m/s (success fraction {fr:.2f}, {c})")
        text = "\n".join(L) + "\n"
        if path is not None:
            Path(path).write_text(text)
        return text


def _g(v, nd=3, top=None):
    if v is None:
        return ""
    if top is not None and v >= top - 1e-9:
        return f">={top:g}"
    return f"{v:.{nd}f}" if nd != 3 else f"{v:.4g}"


def _cell(r):
    if r.status == "above_range":
        return f">={r.speed:.2f}"
    if r.status == "below_range":
        return f"<{r.first_fail:.2f}"
    return f"{r.speed:.2f}"



# ------------------------------------------------------------------------------------------
# figure
# ------------------------------------------------------------------------------------------
#: Units of the rose's radius on request (``plot_envelope(units=...)``, ``docking envelope --units``).
#: Full scale by Froude scaling: U_full = U_model * sqrt(lambda), lambda the vessel preset's
#: length scale (``EnvelopeResult.full_scale_factor`` = sqrt(lambda)). 1 knot = 1852/3600 m/s
#: (exact). Beaufort number from U10 by the WMO relation U = 0.836 B^(3/2) m/s (WMO-No. 306).
UNITS = ("m/s", "knots", "beaufort")
KNOT = 1852.0 / 3600.0
_BEAUFORT_A = 0.836


def to_full_scale(speed, factor, units):
    """A speed at the scenario's scale (m/s) as full-scale U10 in ``units`` (m/s, knots, beaufort).

    ``factor`` is sqrt(lambda), :attr:`EnvelopeResult.full_scale_factor`; ``units=None``: the
    speed unchanged (scenario scale, m/s)."""
    if speed is None:
        return None
    if units is None:
        return float(speed)
    if units not in UNITS:
        raise ConfigError("units", f"must be one of {', '.join(UNITS)}, got {units!r}")
    u = float(speed) * factor
    if units == "m/s":
        return u
    if units == "knots":
        return u / KNOT
    return (max(u, 0.0) / _BEAUFORT_A) ** (2.0 / 3.0)


def _quay_sectors(base):
    """Bearings (deg) of the quay's edges as seen from the berth, and the quay's angular span."""
    from ..scenario import load
    cfg = load(base)
    betas = cfg["quay"]["beta"]
    return betas


def plot_envelope(result, path=None, *, title=None, rmax=None, units=None):
    """Polar rose like a DP capability plot: north up, clockwise, angle = where the wind comes
    from; solid: time-domain envelope, dashed: quasi-static; the quay drawn in grey.

    ``units``: radius as full-scale U10 in ``"m/s"``, ``"knots"`` or ``"beaufort"`` (Froude
    scaling by the vessel preset's scale, stated on the figure, see :data:`UNITS`); default
    ``None``: ``wind.speed`` at the scenario's scale, m/s. ``rmax`` is in the scenario's m/s."""
    if units is not None and units not in UNITS:
        raise ConfigError("units", f"must be one of {', '.join(UNITS)}, got {units!r}")
    fsf = result.full_scale_factor
    lam = fsf * fsf                                          # the vessel's length scale 1:lam
    conv = lambda v: to_full_scale(v, fsf, units)        # noqa: E731
    unit_label = {"m/s": "m/s", "knots": "kn", "beaufort": "Bft"}.get(units, "m/s")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(11.0, 8.2))
    ax = fig.add_axes([0.05, 0.16, 0.6, 0.74], projection="polar")
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    hi = result.speeds[1]
    qs_all = [r.quasi_static for r in result.rows if r.quasi_static is not None]
    if rmax is None:
        rmax = 1.05 * min(max([hi] + qs_all), 1.5 * hi)
    rmax_s, rmax = rmax, conv(rmax)                          # scenario m/s, radius units
    dirs = np.array(result.directions + [result.directions[0] + 360.0])
    th = np.radians(dirs)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    markers = "osD^vP*Xh"
    # quay: the walls' into-quay normals beta_i; the quay occupies the bearings between them
    try:
        betas = sorted(b % 360.0 for b in _quay_sectors(result.base))
    except ConfigError:
        betas = []
    if betas:
        if len(betas) == 2 and (betas[1] - betas[0]) % 360 <= 180:
            a0, a1 = betas
        else:
            a0, a1 = betas[0] - 90.0, betas[-1] + 90.0
        span = np.radians(np.linspace(a0, a1, 60))
        ax.fill_between(span, 0, rmax, color="0.85", alpha=0.45, zorder=0, lw=0)
        for b in (a0, a1):
            ax.plot([math.radians(b)] * 2, [0, rmax], color="0.3", lw=3.5, solid_capstyle="butt", zorder=1)
        mid = math.radians(0.5 * (a0 + a1))
        ax.text(mid, 0.8 * rmax, "QUAY", ha="center", va="center", fontsize=11, color="0.35", zorder=1,
                fontweight="bold")
    n = len(result.methods)
    for i, m in enumerate(result.methods):
        c = colors[i % len(colors)]
        mk = markers[i % len(markers)]
        lw = 1.2 + 1.6 * (n - 1 - i) / max(1, n - 1)        # first method widest: overlaps stay visible
        rs = [result.row(m, d) for d in result.directions]
        v = np.array([conv(r.speed) if r.speed is not None else 0.0 for r in rs] + [0.0])
        v[-1] = v[0]
        ax.plot(th, v, "-", color=c, lw=lw, marker=mk, ms=3.0 + 0.6 * (n - i), label=f"{m}", zorder=3 + i,
                alpha=0.9)
        if rs[0].quasi_static is not None:
            q = np.array([conv(min(r.quasi_static, rmax_s)) for r in rs] + [0.0])
            q[-1] = q[0]
            ax.plot(th, q, ":", color=c, lw=1.3, alpha=0.9, zorder=2)
        bad = [(math.radians(r.direction_from), conv(vv)) for r in rs for (vv, _f, _c) in r.violations]
        if bad:
            ax.plot([b[0] for b in bad], [b[1] for b in bad], "x", color=c, ms=9, mew=2.2, zorder=20)
    ax.plot([], [], "-", color="0.3", label="time domain (solid)")
    ax.plot([], [], ":", color="0.3", label="quasi-static (dotted)")
    ax.plot([], [], "x", color="0.3", mew=2, label="monotonicity violation")
    if any(r.status == "above_range" for r in result.rows):
        ax.plot(np.radians(np.linspace(0, 360, 200)), np.full(200, conv(hi)), "-", color="0.6", lw=0.8, zorder=1)
        ax.plot([], [], "-", color="0.6", lw=0.8, label=f"top of the range, {conv(hi):.3g} {unit_label} "
                                                        f"(succeeds there)")
    ax.set_rlim(0, rmax)
    if units == "beaufort":
        ax.set_rticks([b for b in range(0, 13) if b <= rmax])
    ax.set_rlabel_position(112.5)
    ax.set_thetagrids(range(0, 360, 30))
    gust = f"at least {result.quantile:.0%} of {len(result.seeds)} gust seeds" if result.seeds else "mean wind"
    scale_txt = "" if units is None else f" ({unit_label}, full scale 1:{lam:.3g})"
    fig.suptitle(title or (f"{result.operation.capitalize()} envelope of {result.base}, {gust}: largest U10 "
                           f"that succeeds{scale_txt}"), fontsize=11)
    ax.legend(loc="upper left", bbox_to_anchor=(1.08, 1.02), fontsize=8.5, frameon=False)
    if units is None:
        radius = (f"radius: U10, m/s at scenario scale (x {fsf:.3g} = full scale, Froude scaling 1:{lam:.3g})")
    else:
        radius = (f"radius: full-scale U10 in {unit_label}: scenario U10 x sqrt({lam:.3g}) = x {fsf:.3g} "
                  f"(Froude scaling, vessel at 1:{lam:.3g})"
                  + ("; Beaufort from U10 = 0.836 B^1.5 m/s (WMO)" if units == "beaufort" else ""))
    notes = [radius + "; angle: where the wind comes FROM, north up, clockwise",
             "grey: the quay (wind from there blows the vessel off it); opposite: open water (blows it onto the quay)",
             "quasi-static beyond the plot drawn on the rim"]
    for a, f, b, s, w, wa, wf in result.comparisons():
        notes.append(f"{a} vs {f}: better in {b}, same in {s}, worse in {w} of {len(result.directions)} "
                     f"directions (tol {result.tol:g}); worst direction {wa:.2f} vs {wf:.2f} m/s (scenario scale)")
    fig.text(0.01, 0.01, "\n".join(notes), fontsize=8)
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)   # as docking.plots does
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig


