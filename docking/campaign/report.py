"""What a campaign found: a success map over two axes, a metric table, a figure.

:func:`campaign_report` takes the rows of :func:`docking.campaign.load_results` (or a database
path) and returns a :class:`CampaignReport`: the fraction of runs that succeeded (status
``ok``) in every cell of two swept keys, the counts by status and failed criterion, and per
metric the number of runs that have it and its minimum, mean and maximum. ``to_text()`` is
what ``docking campaign`` prints, ``to_markdown()`` a Markdown version, ``plot(path)`` the
figure of ``docking campaign --plot FILE.png``.
"""

from __future__ import annotations

import math
import re
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import ConfigError

__all__ = ["CampaignReport", "campaign_report"]

#: A numeric axis with more distinct values than this (e.g. seeded uniform samples) is shown
#: in this many equal-width bins in the success map.
MAX_CELLS = 12


def _is_num(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _sort_key(v):
    if _is_num(v):
        return (0, float(v), "")
    return (1, 0.0, repr(v))


def _fmt(v):
    if _is_num(v):
        return f"{v:.4g}"
    if isinstance(v, list):
        return "[" + ",".join(_fmt(x) for x in v) + "]"
    return str(v)


@dataclass
class _Axis:
    key: str
    labels: list                  # cell labels, in order
    index: callable               # value -> cell index


def _make_axis(key, values):
    distinct = sorted({_hashable(v) for v in values}, key=_sort_key)
    if len(distinct) > MAX_CELLS and all(_is_num(v) for v in distinct):
        lo, hi = float(distinct[0]), float(distinct[-1])
        n = MAX_CELLS
        w = (hi - lo) / n
        labels = [f"{lo + i * w:.3g}..{lo + (i + 1) * w:.3g}" for i in range(n)]
        return _Axis(key, labels, lambda v: min(n - 1, int((float(v) - lo) / w)) if w > 0 else 0)
    pos = {v: i for i, v in enumerate(distinct)}
    return _Axis(key, [_fmt(v) for v in distinct], lambda v: pos[_hashable(v)])


def _hashable(v):
    return tuple(_hashable(x) for x in v) if isinstance(v, list) else v


@dataclass
class CampaignReport:
    """The findings of a campaign (see :func:`campaign_report`).

    Attributes
    ----------
    name : str
    runs : int
        Rows reported.
    status : Counter
        Rows by status: ``ok`` (ran, succeeded), ``failed`` (ran, a criterion or the numerics
        failed), ``error`` (the run function raised).
    causes : Counter
        Failed rows by failed criterion / cause (``error:<type>`` for errors).
    x, y : str or None
        The keys of the success map's columns and rows (``y`` None: one row).
    x_labels, y_labels : list of str
        Cell labels (values, or value ranges of a binned numeric axis).
    ok, n : list of list of int
        ``ok[j][i]`` runs succeeded of ``n[j][i]`` in row j (y), column i (x).
    metrics : dict
        ``{name: (count, min, mean, max)}`` over the rows that ran (status ok or failed),
        non-finite values left out.
    """

    name: str
    runs: int
    status: Counter
    causes: Counter
    x: str | None
    y: str | None
    x_labels: list
    y_labels: list
    ok: list
    n: list
    metrics: dict = field(default_factory=dict)

    def fraction(self, j, i):
        """Success fraction of cell (row j, column i); None for an empty cell."""
        return self.ok[j][i] / self.n[j][i] if self.n[j][i] else None

    # -- text ----------------------------------------------------------------------------
    def _map_lines(self, md=False):
        if self.x is None:
            return []
        head = f"{self.y or ''} \\ {self.x}" if self.y else self.x
        rows = []
        for j, yl in enumerate(self.y_labels):
            cells = []
            for i in range(len(self.x_labels)):
                f = self.fraction(j, i)
                cells.append("-" if f is None else f"{self.ok[j][i]}/{self.n[j][i]}")
            rows.append([yl] + cells)
        table = [[head] + list(self.x_labels)] + rows
        if md:
            out = ["| " + " | ".join(table[0]) + " |", "|---|" + "---:|" * len(self.x_labels)]
            out += ["| " + " | ".join(r) + " |" for r in rows]
            return out
        w = [max(len(r[c]) for r in table) for c in range(len(table[0]))]
        return ["  ".join(s.rjust(w[c]) if c else s.ljust(w[c]) for c, s in enumerate(r)) for r in table]

    def _metric_rows(self):
        return [(m, n, _fmt(lo), _fmt(mean), _fmt(hi)) for m, (n, lo, mean, hi) in self.metrics.items()]

    def to_text(self):
        """Plain text, as ``docking campaign`` prints it."""
        st = ", ".join(f"{self.status.get(k, 0)} {k}" for k in ("ok", "failed", "error"))
        L = [f"{self.name}: {self.runs} runs: {st}"]
        if self.causes:
            L.append("failed by: " + ", ".join(f"{c} {n}" for c, n in self.causes.most_common(6)))
        if self.x is not None:
            L.append(f"success map (runs ok / runs), columns {self.x}" + (f", rows {self.y}" if self.y else "") + ":")
            L += ["  " + s for s in self._map_lines()]
        if self.metrics:
            rows = [("metric", "runs", "min", "mean", "max")] + [tuple(map(str, r)) for r in self._metric_rows()]
            w = [max(len(r[c]) for r in rows) for c in range(5)]
            L.append("metrics over the runs that ran:")
            L += ["  " + "  ".join(s.ljust(w[c]) if c == 0 else s.rjust(w[c]) for c, s in enumerate(r)) for r in rows]
        return "\n".join(L)

    def to_markdown(self, path=None):
        """The report as Markdown (a heading, the failure causes, the map and metric tables);
        written to ``path`` if given; returns the text."""
        st = ", ".join(f"{self.status.get(k, 0)} {k}" for k in ("ok", "failed", "error"))
        L = [f"# Campaign `{self.name}`", "", f"{self.runs} runs: {st}.", ""]
        if self.causes:
            L += ["Failed by: " + ", ".join(f"`{c}` {n}" for c, n in self.causes.most_common()) + ".", ""]
        if self.x is not None:
            L += ["Success map (runs ok / runs):", ""] + self._map_lines(md=True) + [""]
        if self.metrics:
            L += ["| metric | runs | min | mean | max |", "|---|---:|---:|---:|---:|"]
            L += [f"| `{m}` | {n} | {a} | {b} | {c} |" for m, n, a, b, c in self._metric_rows()]
            L.append("")
        text = "\n".join(L)
        if path is not None:
            Path(path).write_text(text)
        return text

    # -- figure --------------------------------------------------------------------------
    def plot(self, path=None):
        """Success map (fraction ok per cell, counts written in) and the metric table; saved to
        ``path`` if given (extension sets the format). Returns the matplotlib figure."""
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import numpy as np

        nx = max(1, len(self.x_labels))
        ny = max(1, len(self.y_labels))
        n_text = len(self.metrics) + (2 if self.causes else 1)
        fig = plt.figure(figsize=(13.0, max(5.0, 1.6 + 0.42 * ny, 1.2 + 0.16 * n_text)))
        ax = fig.add_axes([0.09, 0.16, 0.40, 0.72])
        frac = np.full((ny, nx), np.nan)
        for j in range(len(self.y_labels)):
            for i in range(len(self.x_labels)):
                f = self.fraction(j, i)
                if f is not None:
                    frac[j, i] = f
        cmap = matplotlib.colormaps["RdYlGn"].with_extremes(bad="0.9")
        im = ax.imshow(frac, cmap=cmap, vmin=0, vmax=1, origin="lower", aspect="auto")
        for j in range(len(self.y_labels)):
            for i in range(len(self.x_labels)):
                if self.n[j][i]:
                    ax.text(i, j, f"{self.ok[j][i]}/{self.n[j][i]}", ha="center", va="center", fontsize=8,
                            color="black")
        ax.set_xticks(range(nx), self.x_labels or [""], rotation=45 if nx > 6 else 0, ha="right" if nx > 6 else "center",
                      fontsize=8)
        ax.set_yticks(range(ny), self.y_labels if self.y else [""], fontsize=8)
        ax.set_xlabel(self.x or "(no axis)")
        ax.set_ylabel(self.y or "")
        cb = fig.colorbar(im, ax=ax, fraction=0.05, pad=0.02)
        cb.set_label("fraction of runs that succeeded")
        st = ", ".join(f"{self.status.get(k, 0)} {k}" for k in ("ok", "failed", "error"))
        fig.suptitle(f"Campaign {self.name}: {self.runs} runs ({st})", fontsize=11)
        lines = []
        if self.causes:
            lines.append("failed by: " + ", ".join(f"{c} {n}" for c, n in self.causes.most_common(5)))
        rows = self._metric_rows()
        if rows:
            lines.append("metrics over the runs that ran:")
            lines.append(f"{'metric':28s} {'runs':>5s} {'min':>10s} {'mean':>10s} {'max':>10s}")
            lines += [f"{m[:28]:28s} {n:5d} {a:>10s} {b:>10s} {c:>10s}" for m, n, a, b, c in rows]
        fig.text(0.60, 0.88, "\n".join(lines), fontsize=8, family="monospace", va="top")
        if path is not None:
            Path(path).parent.mkdir(parents=True, exist_ok=True)   # as docking.plots does
            fig.savefig(path, dpi=110)
            plt.close(fig)
        return fig


def campaign_report(rows, campaign=None, *, axes=None, name=None):
    """A :class:`CampaignReport` of campaign rows.

    Parameters
    ----------
    rows : list of dict or path
        Rows of :func:`docking.campaign.load_results` (nested, ``flat=False``), or a database path.
    campaign : Campaign, optional
        Its axes are the default map axes (first two swept keys) and its name the report's.
    axes : sequence of str, optional
        One or two keys for the map (columns, rows); default: the campaign's first two axes
        that take more than one value, else the first two parameters that vary.
    """
    if isinstance(rows, (str, Path)):
        from .store import load_results
        rows = load_results(rows)
    rows = list(rows)
    params = [r.get("params") or {} for r in rows]
    varying = []
    candidates = [a.key for a in campaign.axes] if campaign is not None else []
    for p in params:
        for k in p:
            if k not in candidates:
                candidates.append(k)
    for k in candidates:
        vals = {_hashable(p.get(k)) for p in params}
        if len(vals) > 1:
            varying.append(k)
    if axes is None:
        axes = varying[:2]
    else:
        axes = list(axes)
        if not 1 <= len(axes) <= 2:
            raise ConfigError("axes", f"give one or two keys for the success map, got {len(axes)}")
        known = set(candidates)
        for k in axes:
            if k not in known:
                raise ConfigError("axes", f"{k!r} is not a key of this campaign's runs; keys: "
                                          f"{', '.join(candidates[:10]) or '(none)'}")
    ax_x = _make_axis(axes[0], [p.get(axes[0]) for p in params]) if axes else None
    ax_y = _make_axis(axes[1], [p.get(axes[1]) for p in params]) if len(axes) > 1 else None
    nx = len(ax_x.labels) if ax_x else 0
    ny = len(ax_y.labels) if ax_y else 1
    ok = [[0] * nx for _ in range(ny)]
    n = [[0] * nx for _ in range(ny)]
    status, causes = Counter(), Counter()
    values = {}
    for r, p in zip(rows, params):
        status[r["status"]] += 1
        if r["status"] == "error":
            causes[f"error:{r.get('error_type')}"] += 1
        elif r["status"] == "failed":
            res = r.get("result") if isinstance(r.get("result"), dict) else {}
            # the criterion's name (not the words of the failure, which may carry numbers)
            crit = r.get("failed_criterion") or res.get("failed_criterion") or str(r.get("failure") or "unknown")
            causes[re.split(r"[:(]", crit, maxsplit=1)[0].strip() or "unknown"] += 1
        if r["status"] != "error":
            for m, v in (r.get("metrics") or {}).items():
                if _is_num(v) and math.isfinite(v):
                    values.setdefault(m, []).append(float(v))
        if ax_x is not None:
            i = ax_x.index(p.get(ax_x.key))
            j = ax_y.index(p.get(ax_y.key)) if ax_y else 0
            n[j][i] += 1
            ok[j][i] += r["status"] == "ok"
    metrics = {m: (len(v), min(v), sum(v) / len(v), max(v)) for m, v in sorted(values.items())}
    nm = name or (campaign.name if campaign is not None else
                  next((r.get("campaign") for r in rows if r.get("campaign")), "campaign"))
    return CampaignReport(name=nm, runs=len(rows), status=status, causes=causes,
                          x=ax_x.key if ax_x else None, y=ax_y.key if ax_y else None,
                          x_labels=ax_x.labels if ax_x else [], y_labels=ax_y.labels if ax_y else [""],
                          ok=ok, n=n, metrics=metrics)
