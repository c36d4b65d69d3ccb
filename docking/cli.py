"""The ``docking`` command line.

::

    docking list
    docking run NAME|FILE.toml [--set KEY=VALUE]... [--json] [--check] [--plot FILE.png] [--animate FILE.gif]
    docking show NAME|FILE.toml [--set KEY=VALUE]...
    docking keys [TABLE] [--markdown]
    docking reproduce [--out DIR] [--update-docs] [--check]
    docking envelope [NAME] [--methods ...] [--out DIR] ...
    docking campaign FILE.toml [--db FILE] [--workers N | --dask-local N | --scheduler ADDR]
    docking --version

Every invocation ends with exit code 0 (it ran; the verdict is in the output), 1 (it ran, ``--check``
was given and a criterion failed) or 2 (refused: one line on stderr naming the key, file or argument
and what is allowed), never a traceback; Ctrl-C ends with 130 and one line. Warnings that numpy or
scipy raise inside a run are collected into one ``warnings:`` line of the output (and the
``"warnings"`` list of ``--json``). See docs/design.md for the contracts.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import tempfile
import warnings

from .errors import ConfigError

__all__ = ["main", "build_parser"]

SUMMARY_KEYS = (
    ("berthing_time", "s"), ("first_contact_time", "s"), ("impact_speed", "m/s"), ("max_bounce", "m"),
    ("unberthing_start", "s"), ("handover_time", "s"), ("clear_time", "s"), ("clear_duration", "s"),
    ("recontact", ""), ("recontact_speed", "m/s"), ("max_thrust_utilisation", ""), ("final_pose_error", "m"),
    ("max_penetration", "m"), ("slide_distance", "m"), ("impact_speed_full_scale", "m/s"),
    ("berthing_energy_full_scale", "J"), ("hold_lost", ""), ("hold_lost_time", "s"), ("aborted", ""),
    ("abort_time", "s"), ("abort_cause", ""),
)

#: Exit codes of the contract.
EXIT_OK, EXIT_CHECK_FAILED, EXIT_REFUSED, EXIT_INTERRUPTED = 0, 1, 2, 130


def _one_line(text, limit=400):
    """``text`` as one printable line of at most ``limit`` characters."""
    text = str(text).replace("\r\n", " ").replace("\n", " ").replace("\r", " ")
    text = "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in text)
    return text if len(text) <= limit else text[:limit] + "..."


_STATE_DUMP = re.compile(r"\[[-+0-9.eEnaif, ]*\]")


def _no_state(text):
    """``text`` with each state vector it quotes (a bracketed list of more than three numbers, as
    hybrid.solve's failure messages give ``x``) written as its length: ``x=[70 values]``. The full
    message stays in ``solution.message`` and in ``--json``'s ``failure``."""
    def short(m):
        n = m.group(0).count(",") + 1
        return f"[{n} values]" if n > 3 else m.group(0)
    return _STATE_DUMP.sub(short, str(text))


def _not_empty(flag, value, what):
    """Refuse an option given as an empty string (``--db ''`` would fall back to the default)."""
    if value is not None and not value.strip():
        raise ConfigError(flag, f"needs {what}, got an empty string")


def _write_err(line):
    enc = getattr(sys.stderr, "encoding", None) or "utf-8"
    try:
        sys.stderr.write(line.encode(enc, "backslashreplace").decode(enc, "replace") + "\n")
        sys.stderr.flush()
    except (OSError, ValueError):         # pragma: no cover - stderr closed
        pass


def _error(message):
    _write_err(f"docking: error: {_one_line(message)}")


class _Parser(argparse.ArgumentParser):
    def error(self, message):          # one line, exit 2
        _error(message)
        sys.exit(EXIT_REFUSED)


def _version():
    """The version of this source tree (its pyproject.toml), else of the installed distribution."""
    import re
    here = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "pyproject.toml")
    try:
        with open(here, encoding="utf-8") as fh:
            m = re.search(r'^version\s*=\s*"([^"]+)"', fh.read(), re.M)
        if m:
            return m.group(1)
    except OSError:
        pass
    try:
        from importlib.metadata import version
        return version("hybrid-docking")
    except Exception:
        return "unknown"


def _overrides(pairs):
    out = {}
    for p in pairs or ():
        if "=" not in p:
            raise ConfigError("--set", f"expects KEY=VALUE (e.g. wind.speed=3.5), got {_one_line(repr(p), 80)}")
        k, v = p.split("=", 1)
        if not k.strip():
            raise ConfigError("--set", f"expects KEY=VALUE with a scenario key before '=' (e.g. wind.speed=3.5), "
                                       f"got {_one_line(repr(p), 80)}")
        out[k.strip()] = v.strip()
    return out


def _fmt(v, unit):
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, str):
        return v
    return f"{v:.4g} {unit}".rstrip()


def _figure_formats():
    from matplotlib.backend_bases import FigureCanvasBase
    return sorted("." + k for k in FigureCanvasBase.get_supported_filetypes())


def _check_output(flag, path, allowed):
    """Refuse (ConfigError naming ``flag``) an output path that cannot be written, before any work."""
    if path is None:
        return None
    if not path.strip():
        raise ConfigError(flag, f"needs a file name ending in {', '.join(allowed)}, got an empty string")
    if "\0" in path:
        raise ConfigError(flag, "is not a file name (it holds a NUL byte)")
    ext = os.path.splitext(path)[1].lower()
    if ext not in allowed:
        raise ConfigError(flag, f"unknown format {ext or '(no extension)'!r} of {_one_line(path, 80)}; "
                                f"allowed: {', '.join(allowed)}")
    try:
        if os.path.isdir(path):
            raise ConfigError(flag, f"{_one_line(path, 80)} is a folder; give a file name")
        parent = os.path.dirname(os.path.abspath(path))
        while parent and not os.path.exists(parent):
            parent = os.path.dirname(parent)
        if parent and not os.path.isdir(parent):
            raise ConfigError(flag, f"cannot create {_one_line(path, 80)}: {_one_line(parent, 80)} is a file, "
                                    f"not a folder")
        if parent and not os.access(parent, os.W_OK):
            raise ConfigError(flag, f"cannot write {_one_line(path, 80)}: {_one_line(parent, 80)} is not writable")
        if parent:
            # access() says yes to root everywhere (/proc too): make a file there to be sure
            try:
                with tempfile.TemporaryFile(dir=parent):
                    pass
            except OSError as exc:
                raise ConfigError(flag, f"cannot write {_one_line(path, 80)}: no file can be made in "
                                        f"{_one_line(parent, 80)} ({exc.strerror or type(exc).__name__})") from None
    except ConfigError:
        raise
    except (OSError, ValueError) as exc:
        raise ConfigError(flag, f"cannot write {_one_line(path, 80)}: {exc}") from None
    return path


def _warning_summary(caught, limit=3):
    """One text per distinct warning, ``"RuntimeWarning: overflow encountered in multiply (x6)"``."""
    counts = {}
    for w in caught:
        key = f"{w.category.__name__}: {_one_line(w.message, 120)}"
        counts[key] = counts.get(key, 0) + 1
    items = [f"{k} (x{n})" if n > 1 else k for k, n in counts.items()]
    if len(items) > limit:
        items = items[:limit] + [f"and {len(items) - limit} more kinds"]
    return items


def _mode_text(m):
    name = m.get("name") or f"sup {m['sup']}"
    return f"{name} at {m['t']:.1f} s"


def cmd_list(args):
    from .scenario import list_scenarios
    rows = list_scenarios()
    w = max(len(n) for n, _ in rows)
    for name, desc in rows:
        print(f"{name:{w}s}  {desc}")
    return EXIT_OK


def cmd_run(args):
    from .api import run
    allowed = _figure_formats() if args.plot is not None else ()
    _check_output("--plot", args.plot, allowed)
    _check_output("--animate", args.animate, (".gif",))
    overrides = _overrides(args.set)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = run(args.scenario, overrides)
        n_run = len(caught)                  # the run's own; the figure's (layout, fonts) come after
        if args.plot or args.animate:
            from . import plots
            spec = getattr(res.loop, "controller_spec", None)
            try:
                if args.plot:
                    plots.save((getattr(spec, "plot", None) or plots.plot_overview)(res), args.plot)
                if args.animate:
                    (getattr(spec, "animate", None) or plots.animate)(res, args.animate)
            except OSError as exc:
                flag = "--animate" if args.animate and not args.plot else "--plot"
                raise ConfigError(flag, f"cannot write the figure: {exc.strerror or exc}") from None
    warned = _warning_summary(caught)
    numerical = _warning_summary(caught[:n_run])
    if args.json:
        data = res.to_json()
        data["warnings"] = warned
        print(json.dumps(data, indent=2))
    else:
        verdict = "SUCCESS" if res.success else f"FAILED ({res.failed_criterion}): {_no_state(res.failure)}"
        if not res.success and numerical:
            verdict += f" (numerical warnings: {numerical[0]})"
        print(f"{res.scenario}: {verdict}")
        print("modes: " + ", ".join(_mode_text(m) for m in res.modes))
        print(f"termination {res.solution.termination}, {res.solution.jump_count} jumps, "
              f"{res.wall_time_s:.2f} s wall for {res.solution.t_final:g} s simulated")
        if res.report:                  # the controller's own summary (docking.platform: judge)
            for line in res.report:
                print(line)
        else:
            for k, unit in SUMMARY_KEYS:
                print(f"  {k:24s} {_fmt(res.metrics.get(k), unit)}")
        if warned:
            print("warnings: " + "; ".join(warned))
        if args.plot:
            print(f"figure: {args.plot}")
        if args.animate:
            print(f"animation: {args.animate}")
    if args.check and not res.success:
        return EXIT_CHECK_FAILED
    return EXIT_OK


def cmd_show(args):
    from .scenario import dumps, load
    cfg = load(args.scenario, _overrides(args.set))
    sys.stdout.write(dumps(cfg))
    return EXIT_OK


def cmd_keys(args):
    from . import schema
    if args.markdown:
        if args.table is not None:
            raise ConfigError("--markdown", "writes every table; give no TABLE")
        sys.stdout.write(schema.markdown())
    else:
        if args.table is not None and not args.table.strip():
            raise ConfigError("TABLE", f"must be one of {', '.join(t or '(top level)' for t in schema.TABLES)}, "
                                          f"got an empty string")
        print(schema.describe(args.table))
    return EXIT_OK


def cmd_reproduce(args):
    from .reproduce import reproduce
    out = args.out
    if not out or not out.strip() or "\0" in out:
        raise ConfigError("--out", f"needs a folder name, got {_one_line(repr(out), 80)}")
    if os.path.exists(out) and not os.path.isdir(out):
        raise ConfigError("--out", f"{_one_line(out, 80)} is a file; give a folder (it is created if missing)")
    probe = os.path.abspath(out)
    while probe and not os.path.exists(probe):
        probe = os.path.dirname(probe)
    if probe and not os.path.isdir(probe):
        raise ConfigError("--out", f"cannot create {_one_line(out, 80)}: {_one_line(probe, 80)} is a file")
    docs = args.docs if args.update_docs else None
    if docs is not None:
        _check_output("--docs", docs, (".md",))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            rep = reproduce(out, docs=docs, figures=not args.no_figures)
        except OSError as exc:
            flag, where = ("--docs", docs) if docs is not None and exc.filename is not None and \
                os.path.abspath(str(exc.filename)) == os.path.abspath(docs) else ("--out", out)
            raise ConfigError(flag, f"cannot write {_one_line(str(where), 80)}: {exc.strerror or exc}") from None
    print(f"{rep.agree} of {rep.total} claims agree (without fitting; {rep.fitted} fitted, {rep.partial} partial)")
    for line in rep.disagree:
        print(f"  {line}")
    print(f"wrote {rep.report}" + (f" and {rep.docs}" if rep.docs else ""))
    warned = _warning_summary(caught)
    if warned:
        print("warnings: " + "; ".join(warned))
    if args.check and rep.agree < rep.total:
        return EXIT_CHECK_FAILED
    return EXIT_OK


# -- docking campaign / docking envelope ---------------------------------------------------
def _printable_error(exc, limit=300):
    """A ConfigError whose text is one printable line (user bytes may hold newlines), cut to ``limit``."""
    def clean(t):
        t = "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(t))
        return t if len(t) <= limit else t[:limit] + "..."
    return ConfigError(clean(exc.field), clean(exc.problem))


def _interrupted(what, exc):
    """Ctrl-C: one line (the campaign runner's, saying where the finished runs are, or this one), exit 130."""
    if not getattr(exc, "docking_reported", False):
        sys.stderr.write(f"docking {what}: interrupted\n")
    return 130


def cmd_campaign(args):
    try:
        from .campaign import Campaign, load_results, run_campaign
        from .campaign.report import campaign_report
        camp = Campaign.from_toml(args.file, max_runs=args.max_runs)
        _not_empty("--db", args.db, "a file name")
        db = args.db or os.path.splitext(args.file)[0] + ".db"
        if args.plot is not None:
            _check_output("--plot", args.plot, _figure_formats())
        axes = None
        if args.axes is not None:
            axes = [a.strip() for a in args.axes.split(",") if a.strip()]
            known = [a.key for a in camp.axes] + [k for k in camp.fixed if k not in {a.key for a in camp.axes}]
            if not 1 <= len(axes) <= 2 or len(set(axes)) != len(axes):
                raise ConfigError("--axes", f"give one or two different keys for the success map, got {args.axes!r}")
            for k in axes:                               # before the runs, not after them
                if k not in known:
                    raise ConfigError("--axes", f"{k!r} is not a key of this campaign; its axes: "
                                                f"{', '.join(a.key for a in camp.axes) or '(none)'}")
        summary = run_campaign(camp, db, workers=args.workers, scheduler=args.scheduler,
                               dask_local=args.dask_local, progress=not args.no_progress,
                               retry_errors=args.retry_errors)
        print(summary)
        rows = load_results(db, keys=summary.keys)
        rep = campaign_report(rows, camp, axes=axes)
        print(rep.to_text())
        failed = [r for r in rows if r["status"] != "ok"]
        for r in failed[:10]:
            print(f"  {r['status']}: {r['params']}: {r.get('failure') or r.get('error')}")
        if len(failed) > 10:
            print(f"  ... and {len(failed) - 10} more (docking.campaign.load_results({db!r}))")
        if args.plot is not None:
            try:
                rep.plot(args.plot)
            except OSError as exc:
                raise ConfigError("--plot", f"cannot write {_one_line(args.plot, 80)}: {exc.strerror or exc}") from None
            print(f"figure: {args.plot}")
        return 0
    except ConfigError as exc:
        raise _printable_error(exc) from None
    except KeyboardInterrupt as exc:
        return _interrupted("campaign", exc)


def add_envelope_arguments(parser):
    """Arguments of ``docking envelope``."""
    from .envelope import DEFAULT_BASE, DEFAULT_METHODS, OPERATIONS
    from .envelope.methods import _SPEC_HELP
    from .envelope.report import UNITS
    parser.add_argument("base", nargs="?", default=DEFAULT_BASE,
                        help=f"base scenario name or FILE.toml (default {DEFAULT_BASE})")
    parser.add_argument("--operation", default="unberthing", choices=tuple(OPERATIONS),
                        help="what success means (default unberthing)")
    parser.add_argument("--methods", default=DEFAULT_METHODS,
                        help=f"comma-separated method specs (default {DEFAULT_METHODS}); {_SPEC_HELP}")
    parser.add_argument("--directions", default="0:360:20",
                        help="wind from, deg: START:STOP:STEP (stop excluded) or a comma list (default 0:360:20)")
    parser.add_argument("--speeds", default="0:6", help="bisection range of wind.speed, LO:HI m/s (default 0:6)")
    parser.add_argument("--tol", type=float, default=0.25, help="bisection tolerance, m/s (default 0.25)")
    parser.add_argument("--seeds", type=int, default=None, help="gusts: this many NORSOK seeds per speed")
    parser.add_argument("--quantile", type=float, default=None,
                        help="with --seeds: fraction of seeds that must succeed (default 0.95)")
    parser.add_argument("--check-below", type=int, default=1,
                        help="monotonicity check: extra speeds run below each result (default 1)")
    parser.add_argument("--set", action="append", metavar="KEY=VALUE",
                        help="override a scenario key in every run (repeatable), e.g. criteria.clear_within=45")
    parser.add_argument("--max-runs", type=int, default=None, metavar="N",
                        help="refuse an envelope that may need more than N runs (default 100000)")
    parser.add_argument("--units", default=None, choices=tuple(UNITS),
                        help="radius of the rose in full-scale U10 (Froude scaling from the vessel preset's "
                             "scale) in these units; default: wind.speed at the scenario's scale, m/s")
    g = parser.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, default=None, help="local worker processes (0: in-process)")
    g.add_argument("--dask-local", type=int, default=None, metavar="N", help="a Dask LocalCluster of N workers")
    g.add_argument("--scheduler", default=None, metavar="ADDR", help="a running Dask scheduler")
    parser.add_argument("--db", default=None, help="SQLite file of the runs (default DIR/envelope.db)")
    parser.add_argument("--out", default="out/envelope", help="folder for envelope.png/.csv/.md (default out/envelope)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--no-quasi", action="store_true",
                        help="no quasi-static balance beside the runs (needed for a controller or "
                             "unberthing method other than the thesis's UNB1/UNB2)")


def cmd_envelope(args):
    from pathlib import Path
    try:
        from .envelope import envelope, plot_envelope
        _not_empty("--out", args.out, "a folder name")
        _not_empty("--db", args.db, "a file name")
        if args.quantile is not None and args.seeds is None:
            raise ConfigError("--quantile", "counts the gust seeds that succeed: give it with --seeds N")
        out = Path(args.out)
        if out.exists() and not out.is_dir():
            raise ConfigError("--out", f"{out} is a file; give a folder for envelope.png/.csv/.md")
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError("--out", f"cannot make folder {out}: {exc.strerror or exc}") from None
        db = args.db or str(out / "envelope.db")
        res = envelope(args.base, args.directions, args.methods, operation=args.operation, speeds=args.speeds,
                       tol=args.tol, seeds=args.seeds, db=db, workers=args.workers, scheduler=args.scheduler,
                       dask_local=args.dask_local, quantile=0.95 if args.quantile is None else args.quantile,
                       fixed=_overrides(args.set),
                       check_below=args.check_below, progress=not args.no_progress, max_runs=args.max_runs,
                       quasi=not args.no_quasi)
        md = res.to_markdown(out / "envelope.md")
        res.to_csv(out / "envelope.csv")
        plot_envelope(res, out / "envelope.png", units=args.units)
        print(md)
        print(f"{res.runs_total} runs ({res.runs_executed} new) in {res.rounds} rounds, {res.wall_time_s:.1f} s; "
              f"wrote {out / 'envelope.png'}, {out / 'envelope.csv'}, {out / 'envelope.md'} (runs in {db})")
        return 0
    except ConfigError as exc:
        raise _printable_error(exc) from None
    except KeyboardInterrupt as exc:
        return _interrupted("envelope", exc)


def build_parser():
    p = _Parser(prog="docking", description="Mode-based hybrid docking of surface vessels (Steinsvik 2019).")
    p.add_argument("--version", action="version", version=f"docking {_version()}")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)
    sub.required = True
    sub.add_parser("list", help="list the shipped scenarios").set_defaults(func=cmd_list)
    r = sub.add_parser("run", help="run one scenario")
    r.add_argument("scenario", help="scenario name (see `docking list`) or a TOML file")
    r.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key (repeatable)")
    r.add_argument("--json", action="store_true", help="print one JSON object")
    r.add_argument("--check", action="store_true", help="exit 1 if a success criterion failed")
    r.add_argument("--plot", metavar="FILE.png", help="save the overview figure (any matplotlib format)")
    r.add_argument("--animate", metavar="FILE.gif", help="save an animation seen from above")
    r.set_defaults(func=cmd_run)
    sh = sub.add_parser("show", help="print a resolved scenario as TOML (every key, defaults filled in)")
    sh.add_argument("scenario", help="scenario name (see `docking list`) or a TOML file")
    sh.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key (repeatable)")
    sh.set_defaults(func=cmd_show)
    k = sub.add_parser("keys", help="list the scenario keys: type, unit, range, default, source")
    k.add_argument("table", nargs="?", help="only this table (e.g. wind)")
    k.add_argument("--markdown", action="store_true", help="print docs/scenario-keys.md")
    k.set_defaults(func=cmd_keys)
    rp = sub.add_parser("reproduce", help="run every thesis case: claim tally, figures and a Markdown report")
    rp.add_argument("--out", default="out/reproduction",
                    help="folder for the report and figures (default out/reproduction)")
    rp.add_argument("--update-docs", action="store_true", help="also write the tracked report (--docs)")
    rp.add_argument("--docs", default="docs/reproduction.md",
                    help="tracked report written with --update-docs (default docs/reproduction.md)")
    rp.add_argument("--no-figures", action="store_true", help="skip the figures")
    rp.add_argument("--check", action="store_true", help="exit 1 if a claim disagrees")
    rp.set_defaults(func=cmd_reproduce)
    c = sub.add_parser("campaign", help="run a campaign file (grid or seeded samples of scenario keys)")
    c.add_argument("file", metavar="FILE.toml", help="campaign file (docs/campaigns.md)")
    c.add_argument("--db", help="SQLite results file (default: FILE.db beside the campaign)")
    g = c.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, help="local worker processes (default: one per CPU; 0 = in-process)")
    g.add_argument("--dask-local", type=int, metavar="N", help="run on a Dask LocalCluster of N workers")
    g.add_argument("--scheduler", metavar="ADDRESS", help="run on the Dask scheduler at ADDRESS")
    c.add_argument("--retry-errors", action="store_true", help="run again the runs that raised")
    c.add_argument("--max-runs", type=int, default=None, metavar="N",
                   help="refuse a campaign of more than N runs (default: [campaign] max_runs, else 100000)")
    c.add_argument("--plot", metavar="FILE.png", help="save the report figure: success map over two axes")
    c.add_argument("--axes", metavar="KEY,KEY", help="the two axes of the success map (default: the first two)")
    c.add_argument("--no-progress", action="store_true", help="no progress bar")
    c.set_defaults(func=cmd_campaign)
    e = sub.add_parser("envelope", help="capability envelope over wind speed and direction")
    add_envelope_arguments(e)
    e.set_defaults(func=cmd_envelope)
    return p


def main(argv=None):
    """Run the ``docking`` command with ``argv`` (default ``sys.argv[1:]``); return the exit code."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:        # --help, --version (0) and usage errors (2, already printed)
        return exc.code if isinstance(exc.code, int) else EXIT_REFUSED
    except KeyboardInterrupt:
        _write_err("docking: interrupted")
        return EXIT_INTERRUPTED
    try:
        return args.func(args)
    except ConfigError as exc:
        _error(exc)
        return EXIT_REFUSED
    except KeyboardInterrupt:
        _write_err("docking: interrupted")
        return EXIT_INTERRUPTED
    except BrokenPipeError:      # pragma: no cover
        return EXIT_OK
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else EXIT_REFUSED
    except MemoryError:
        _error(f"{args.command}: ran out of memory")
        return EXIT_REFUSED
    except OSError as exc:       # a file the command was given cannot be read or written
        if exc.filename is not None:
            _error(f"{exc.filename}: {exc.strerror or type(exc).__name__}")
        else:
            _error(f"{args.command}: {type(exc).__name__}: {exc}")
        return EXIT_REFUSED
    except UnicodeDecodeError as exc:
        _error(f"{args.command}: a file it was given is not UTF-8 text (byte 0x{exc.object[exc.start]:02x} at "
               f"offset {exc.start})")
        return EXIT_REFUSED
    except Exception as exc:     # a bug of ours: still one line and a stated cause
        _error(f"internal error in `docking {args.command}` (please report it): {type(exc).__name__}: {exc}")
        return EXIT_REFUSED


if __name__ == "__main__":      # pragma: no cover
    sys.exit(main())
