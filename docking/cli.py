"""The ``docking`` command line (DESIGN.md §5).

::

    docking list
    docking run NAME|FILE.toml [--set KEY=VALUE]... [--json] [--plot FILE.png] [--animate FILE.gif]
    docking reproduce [--out DIR]
    docking envelope [NAME] [--methods ...] [--out DIR] ...
    docking campaign FILE.toml [--db FILE] [--workers N | --dask-local N | --scheduler ADDR]

A bad scenario, key or value exits with code 2 and one line naming the key and
what is allowed.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

from .errors import ConfigError

__all__ = ["main"]

SUMMARY_KEYS = (
    ("berthing_time", "s"), ("first_contact_time", "s"), ("impact_speed", "m/s"), ("max_bounce", "m"),
    ("unberthing_start", "s"), ("handover_time", "s"), ("clear_time", "s"), ("clear_duration", "s"),
    ("recontact", ""), ("recontact_speed", "m/s"), ("max_thrust_utilisation", ""), ("final_pose_error", "m"),
)


class _Parser(argparse.ArgumentParser):
    def error(self, message):          # one line, exit 2
        sys.stderr.write(f"docking: error: {message}\n")
        sys.exit(2)


def _overrides(pairs):
    out = {}
    for p in pairs or ():
        if "=" not in p:
            raise ConfigError("--set", f"expects KEY=VALUE (e.g. wind.speed=3.5), got {p!r}")
        k, v = p.split("=", 1)
        out[k.strip()] = v.strip()
    return out


def _fmt(v, unit):
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    return f"{v:.4g} {unit}".rstrip()


def cmd_list(args):
    from .scenario import list_scenarios
    rows = list_scenarios()
    w = max(len(n) for n, _ in rows)
    for name, desc in rows:
        print(f"{name:{w}s}  {desc}")
    return 0


def cmd_run(args):
    from .api import run
    res = run(args.scenario, _overrides(args.set))
    if args.plot or args.animate:
        from . import plots
        if args.plot:
            plots.save(plots.plot_overview(res), args.plot)
        if args.animate:
            plots.animate(res, args.animate)
    if args.json:
        print(json.dumps(res.to_json(), indent=2))
    else:
        verdict = "SUCCESS" if res.success else f"FAILED ({res.failed_criterion}): {res.failure}"
        print(f"{res.scenario}: {verdict}")
        print("modes: " + ", ".join(f"sup {m['sup']} at {m['t']:.1f} s" for m in res.modes))
        print(f"termination {res.solution.termination}, {res.solution.jump_count} jumps, "
              f"{res.wall_time_s:.2f} s wall for {res.solution.t_final:g} s simulated")
        for k, unit in SUMMARY_KEYS:
            print(f"  {k:24s} {_fmt(res.metrics.get(k), unit)}")
        if args.plot:
            print(f"figure: {args.plot}")
        if args.animate:
            print(f"animation: {args.animate}")
    return 0


def cmd_reproduce(args):
    from .reproduce import reproduce
    path = reproduce(args.out, docs=args.docs)
    print(f"wrote {path}")
    return 0


def cmd_campaign(args):
    from .campaign import Campaign, load_results, run_campaign
    camp = Campaign.from_toml(args.file)
    db = args.db or os.path.splitext(args.file)[0] + ".db"
    summary = run_campaign(camp, db, workers=args.workers, scheduler=args.scheduler, dask_local=args.dask_local,
                           progress=not args.no_progress, retry_errors=args.retry_errors)
    print(summary)
    rows = load_results(db, keys=summary.keys)
    failed = [r for r in rows if r["status"] != "ok"]
    for r in failed[:10]:
        print(f"  {r['status']}: {r['params']}: {r.get('failure') or r.get('error')}")
    if len(failed) > 10:
        print(f"  ... and {len(failed) - 10} more (docking.campaign.load_results({db!r}))")
    return 0


def cmd_envelope(args):
    from .envelope import cli_envelope
    return cli_envelope(args)


def build_parser():
    p = _Parser(prog="docking", description="Mode-based hybrid docking of surface vessels (Steinsvik 2019).")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)
    sub.required = True
    sub.add_parser("list", help="list the shipped scenarios").set_defaults(func=cmd_list)
    r = sub.add_parser("run", help="run one scenario")
    r.add_argument("scenario", help="scenario name (see `docking list`) or a TOML file")
    r.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key (repeatable)")
    r.add_argument("--json", action="store_true", help="print one JSON object")
    r.add_argument("--plot", metavar="FILE.png", help="save the overview figure")
    r.add_argument("--animate", metavar="FILE.gif", help="save an animation seen from above")
    r.set_defaults(func=cmd_run)
    rp = sub.add_parser("reproduce", help="run every thesis case: figures and a Markdown table")
    rp.add_argument("--out", default="out/reproduction", help="folder for the figures (default out/reproduction)")
    rp.add_argument("--docs", default="docs/reproduction.md", help="Markdown report (default docs/reproduction.md)")
    rp.set_defaults(func=cmd_reproduce)
    c = sub.add_parser("campaign", help="run a campaign file (grid or seeded samples of scenario keys)")
    c.add_argument("file", metavar="FILE.toml", help="campaign file (docs/campaigns.md)")
    c.add_argument("--db", help="SQLite results file (default: FILE.db beside the campaign)")
    g = c.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, help="local worker processes (default: one per CPU; 0 = in-process)")
    g.add_argument("--dask-local", type=int, metavar="N", help="run on a Dask LocalCluster of N workers")
    g.add_argument("--scheduler", metavar="ADDRESS", help="run on the Dask scheduler at ADDRESS")
    c.add_argument("--retry-errors", action="store_true", help="run again the runs that raised")
    c.add_argument("--no-progress", action="store_true", help="no progress bar")
    c.set_defaults(func=cmd_campaign)
    e = sub.add_parser("envelope", help="capability envelope over wind speed and direction")
    try:
        from .envelope import add_arguments
        add_arguments(e)
    except ImportError:        # pragma: no cover - envelope module not installed
        pass
    e.set_defaults(func=cmd_envelope)
    return p


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ConfigError as exc:
        sys.stderr.write(f"docking: error: {exc}\n")
        return 2
    except BrokenPipeError:      # pragma: no cover
        return 0


if __name__ == "__main__":      # pragma: no cover
    sys.exit(main())
