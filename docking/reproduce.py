"""``docking reproduce``: every thesis case, its figure, and each claim of section 5.3 beside our measurement.

The claims are those listed in docs/thesis-notes.md §4 (Steinsvik 2019, section 5.3 and
the discussion in 6.1-6.2). Each is measured from the runs by a small function below, so
the report is regenerated, never hand-edited: ``agrees`` is decided by the numbers.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field

import numpy as np

from .api import run
from .scenario import list_scenarios

__all__ = ["reproduce", "Reproduction", "CLAIMS"]

N_WALL, E_WALL = 0, 1


def _leave(res, walls=None, clearance=0.05):
    S, t0 = res.signals, res.metrics["unberthing_start"]
    dist = -S["penetration"]
    cols = list(range(dist.shape[1])) if walls is None else list(walls)
    sel = (S["t"] >= t0) & np.all(dist[:, cols] >= clearance, axis=1)
    return float(S["t"][sel][0] - t0) if sel.any() else math.inf


def _at(res, t):
    S = res.signals
    k = min(int(np.searchsorted(S["t"], t)), S["t"].size - 1)
    return k


def _window(res, a, b):
    t = res.signals["t"]
    return (t >= a) & (t <= b)


def _peak_x(res, span=10.0):
    t0 = res.metrics["unberthing_start"]
    return float(res.signals["tau_c"][_window(res, t0, t0 + span), 0].min())


def _beyond(res, span=80.0):
    S, t0 = res.signals, res.metrics["unberthing_start"]
    sel = _window(res, t0, t0 + span)
    return float(max((S["N_d"] - S["N"])[sel].max(), (S["E_d"] - S["E"])[sel].max()))


# Each claim: (number, figure, scenarios, thesis statement, measure(runs) -> (measured text, agrees, note))
def c1(r):
    a, b = _leave(r["s1_unb1_noreset"]), _leave(r["s1_unb1_reset05"])
    return f"leaves the quay (5 cm off both walls) {a:.1f} s after departure (reset 0.5 m: {b:.1f} s)", a > 4 * b, ""


def c2(r):
    a = _leave(r["s1_unb1_reset05"])
    x = r["s1_unb1_reset05"].signals
    t0 = r["s1_unb1_reset05"].metrics["unberthing_start"]
    sel = _window(r["s1_unb1_reset05"], t0, t0 + 60)
    over = float((x["N_d"] - x["N"])[sel].max())
    return f"leaves in {a:.1f} s; passes its reference in N by {100 * over:.1f} cm", a < 3.0, \
        "the small oscillation in N shows as the overshoot of the reference"


def c3(r):
    a, b = _leave(r["s1_unb1_reset01"]), _leave(r["s1_unb1_noreset"])
    return f"leaves in {a:.1f} s (no reset: {b:.1f} s)", a < b, ""


def c4(r):
    res = r["s1_unb1_reset05"]
    S = res.signals
    tb = res.metrics["berthing_time"]
    sel = _window(res, tb + 5, res.metrics["unberthing_start"] - 1)
    dp_x = S["tau_pid"][sel, 0]
    k = _at(res, tb)
    ok = dp_x.min() < 0 and abs(S["tau_pid"][_at(res, res.metrics["unberthing_start"]) - 1, 0]) < abs(dp_x.min())
    return (f"after the switch tau_PID,X goes to {dp_x.min():.2f} N, then decays to "
            f"{S['tau_pid'][_at(res, res.metrics['unberthing_start']) - 1, 0]:.2f} N; tau_c,X = "
            f"{S['tau_c'][k + 1, 0]:.2f} N right after the switch"), bool(ok), ""


def c5(r):
    a, b = _peak_x(r["s1_unb1_reset05"]), _peak_x(r["s1_unb1_reset01"])
    return f"{a:.2f} N (0.5 m), {b:.2f} N (0.1 m)", -5 < a < -3.5 and -1.3 < b < -0.6, \
        "K_p,surge = 8.78 N/m (our DP tuning, docs/thesis-notes.md §7) times the reset distance", (a, b)


def c6(r):
    a, b = r["s1_unb2_reset05"], r["s1_unb2_reset05_sw2"]
    ha = a.metrics["handover_time"] - a.metrics["unberthing_start"]
    hb = b.metrics["handover_time"] - b.metrics["unberthing_start"]
    return (f"hand-over {ha:.1f} s (SW1) vs {hb:.1f} s (SW2) after departure; cleared {a.metrics['clear_duration']:.1f} s "
            f"vs {b.metrics['clear_duration']:.1f} s"), abs(ha - hb) < 1.0, \
        ("our proxy vessel (Fossen's supply-ship model) is faster in surge (here E) than in sway (N), so the E wall "
         "is cleared first and SW1 hands over earlier; the thesis's vessel cleared both at once")


def c7(r):
    a = _beyond(r["s1_unb2_noreset"])
    return f"runs {100 * a:.0f} cm past its reference", a > 0.3, ""


def c8(r):
    a = _beyond(r["s1_unb2_reset05"])
    return f"at most {100 * a:.0f} cm past its reference", a < 0.1, ""


def c9(r):
    res = r["s1_unb2_noreset"]
    t0 = res.metrics["unberthing_start"]
    x = res.signals["tau_pid"][_window(res, t0, t0 + 60), 0]
    same_shape = x.max() > 1.5 and x.min() < -0.5
    close = 0.75 < x.max() / 2.5 < 1.33 and 0.75 < x.min() / -1.5 < 1.33
    return f"tau_PID,X between {x.max():+.1f} N and {x.min():+.1f} N", \
        (True if close else "partial") if same_shape else False, \
        "same rise-then-reversal, off by a factor (different vessel and gains)", (x.max(), x.min())


def c10(r):
    res = r["s1_unb2_reset05"]
    k = _at(res, res.metrics["handover_time"])
    S = res.signals
    d = float(np.abs(S["tau_c"][k + 1, :2] - S["tau_c"][k - 1, :2]).max())
    return f"tau_c changes by {d:.2f} N at the hand-over", d < 1.0, \
        ("the vessel reaches the hand-over point at ~0.1 m/s while the reset reference rests there, so DP's "
         "derivative term brakes at once")


def c11(r):
    res = r["s2_unb1_reset05"]
    return f"leaves N wall in {_leave(res, [N_WALL]):.1f} s; success {res.success}", res.success and \
        _leave(res, [N_WALL]) < 4.0, ""


def c12(r):
    a, b = _leave(r["s2_unb1_reset01"], [N_WALL]), _leave(r["s2_unb1_reset05"], [N_WALL])
    return f"stays at the N = 3 wall {a:.1f} s (reset 0.5 m: {b:.1f} s)", a > 2 * b, ""


def c13(r):
    res = r["s2_unb2_sw1"]
    h = res.metrics["handover_time"] - res.metrics["unberthing_start"]
    d = -res.signals["penetration"][_at(res, res.metrics["handover_time"])]
    shape = d[N_WALL] < 0.15 and res.success
    return f"hands over {h:.1f} s after departure, {d[N_WALL]:.2f} m from the N wall; success {res.success}", \
        (True if 0.75 < h / 20.0 < 1.33 else "partial") if shape else False, \
        "hands over near the N wall and DP unberths, as in the thesis, but sooner than its ~20 s", h


def c14(r):
    res = r["s2_unb2_sw1_ff"]
    d = -res.signals["penetration"][_at(res, res.metrics["handover_time"])]
    return f"at the hand-over {d[N_WALL]:.2f} m from the N wall, {d[E_WALL]:.2f} m from the E wall", \
        bool(np.all(d >= 0.45)), "faster than without ff, but the surge/sway asymmetry of our vessel hands over first"


def c15(r):
    res = r["s2_unb2_sw2"]
    return f"{'fails' if not res.success else 'succeeds'}: {res.failure}", (not res.success) and \
        res.failed_criterion in ("clear_within", "aborted"), \
        ("a stated failure cause, not 'singularities'; with the abort (ours) the supervisor gives up after "
         "abort.slide_distance along the N wall. Depends on the DP yaw channel kept on at the quay and in UNB2 "
         "(docs/thesis-notes.md A10): the turn to pi is what flips the force")


def c16(r):
    res = r["s2_unb2_sw2_ff"]
    return f"success {res.success}, clear after {res.metrics['clear_duration']:.1f} s", res.success, ""


def c17(r):
    res = r["s2_unb2_sw2_keep90"]
    k = _at(res, res.metrics["handover_time"])
    S = res.signals
    over = float(S["E_d"][k] - S["E"][k])
    return f"success {res.success}; at the hand-over {over:.2f} m past the reference in E", \
        res.success and over > 0.5, ""


def c18(r):
    res = r["s2_unb2_sw2_ff_keep90"]
    return f"success {res.success}, clear after {res.metrics['clear_duration']:.1f} s", res.success, ""


def c19(r):
    res = r["s2_unb2_sw2"]
    t0 = res.metrics["unberthing_start"]
    sel = _window(res, t0 + 0.5, t0 + 40)
    x = res.signals["tau_c"][sel, 0]
    return f"body-x unberthing force goes from {x[0]:+.2f} N to {x[-1]:+.2f} N while turning", \
        x[0] < 0 < x[-1], ""


def c20(r):
    res = r["s2_unb2_sw2_keep90"]
    return f"success {res.success} (heading kept: the force keeps pointing away from the quay)", res.success, ""


def c21(r):
    res = r["s2_unb1_reset05"]
    w = res.signals["tau_wind"][_at(res, 200.0)]
    # evidence: the vessel held at the quay *while the wind blows* (onset to departure), beside the same
    # window of the calm case (the berthing bounce is still dying out at the onset): the wind moves it no further
    onset = res.config["wind"]["onset"]

    def off(x):
        sel = _window(x, onset, x.metrics["unberthing_start"] - 1e-9)
        return float((-x.signals["penetration"][sel]).max()) if sel.any() else math.inf
    wind, calm = off(res), off(r["s1_unb1_reset05"])
    held = wind <= calm + 0.002
    return (f"wind load at the berth heading: X {w[0]:+.2f} N, Y {w[1]:+.2f} N; from the onset ({onset:g} s) to "
            f"departure the vessel is at most {100 * wind:.2f} cm off a wall (calm, same window: "
            f"{100 * calm:.2f} cm)"), abs(w[1]) < 1.05 and held, \
        "windage calibrated to the thesis's Fig. 5.4 (docking/wind.py)", abs(w[1])


def c22(r):
    b = max(x.metrics["max_bounce"] for x in r.values() if x.metrics["max_bounce"] is not None)
    return f"largest bounce over all cases {100 * b:.1f} cm", b < 0.15, \
        ("bias clock from arrival at the quay (thesis 4.2.2), our ramp T = 10 s (the thesis gives none); the earlier "
         "clock from the berthing switch needed T = 25 s, chosen for it, to stay below 15 cm (see below)"), b


def c23(r):
    calm = r["s1_unb1_reset01"].metrics["clear_duration"], r["s1_unb1_reset05"].metrics["clear_duration"]
    wind = _leave(r["s2_unb1_reset01"], [N_WALL]), _leave(r["s2_unb1_reset05"], [N_WALL])
    return (f"calm: clear after {calm[0]:.1f} s (0.1 m) / {calm[1]:.1f} s (0.5 m) with peak thrust "
            f"{r['s1_unb1_reset01'].metrics['max_thrust_utilisation']:.0%} / "
            f"{r['s1_unb1_reset05'].metrics['max_thrust_utilisation']:.0%}; wind: off the N wall after "
            f"{wind[0]:.1f} / {wind[1]:.1f} s"), wind[1] < wind[0], \
        "0.1 m is gentler (less thrust) in calm water, 0.5 m is needed in onshore wind"


def c24(r):
    a, b = r["s1_unb2_reset05"], r["s2_unb2_sw1_ff"]
    return (f"clear after {a.metrics['clear_duration']:.1f} s (calm) vs {b.metrics['clear_duration']:.1f} s "
            f"(wind, ff)"), abs(a.metrics["clear_duration"] - b.metrics["clear_duration"]) < 3.0, ""


def c25(r):
    a, b = r["s2_unb2_sw1"], r["s2_unb2_sw2"]
    return f"SW1 success {a.success}, SW2 success {b.success}", a.success and not b.success, \
        "depends on the DP yaw channel kept on at the quay and in UNB2 (docs/thesis-notes.md A10)"


CLAIMS = [
    (1, "5.5", "s1_unb1_noreset", "UNB1 without reset: slow response, the vessel stays at the quay for some time", c1),
    (2, "5.6a", "s1_unb1_reset05", "reset 0.5 m: rapid unberthing, small oscillation in N", c2),
    (3, "5.6b", "s1_unb1_reset01", "reset 0.1 m: slower but smoother; unberths right after initiation", c3),
    (4, "5.7", "s1_unb1_reset05", "after the berthing switch tau_PID,X goes negative, then tends to 0", c4),
    (5, "5.7", "s1_unb1_reset05/01", "unberthing force about -4 N (0.5 m) and -1 N (0.1 m)", c5),
    (6, "text", "s1_unb2_reset05 SW1/SW2", "without wind SW1 and SW2 give the same result", c6),
    (7, "5.8a", "s1_unb2_noreset", "UNB2 without reset: the desired position is exceeded, oscillation", c7),
    (8, "5.8b", "s1_unb2_reset05", "UNB2 with reset: smoother, no overshoot", c8),
    (9, "5.9a", "s1_unb2_noreset", "tau_PID,X rises to about +2.5 N, then about -1.5 N", c9),
    (10, "5.9b", "s1_unb2_reset05", "with reset no sudden change of force at the hand-over", c10),
    (11, "5.10a", "s2_unb1_reset05", "UNB1 0.5 m withstands the wind and unberths rapidly", c11),
    (12, "5.10b", "s2_unb1_reset01", "UNB1 0.1 m stays at the quay in x for some time", c12),
    (13, "5.11a", "s2_unb2_sw1", "SW1 without ff hands over to DP before clearing x (~20 s); DP then unberths", c13),
    (14, "5.11b", "s2_unb2_sw1_ff", "SW1 with ff: clears both directions before the hand-over", c14),
    (15, "5.12a", "s2_unb2_sw2", "SW2 without ff, heading pi: cannot unberth in x, dragged along the quay", c15),
    (16, "5.12b", "s2_unb2_sw2_ff", "SW2 with ff: smooth unberthing", c16),
    (17, "5.13a", "s2_unb2_sw2_keep90", "SW2 without ff, heading kept: unberths, overshoots ~1.5 m in E", c17),
    (18, "5.13b", "s2_unb2_sw2_ff_keep90", "SW2 with ff, heading kept: smooth", c18),
    (19, "5.14a", "s2_unb2_sw2", "turning flips the body-x unberthing force from negative to positive", c19),
    (20, "5.14b", "s2_unb2_sw2_keep90", "heading kept at pi/2: the force stays above the wind load, it unberths", c20),
    (21, "5.4", "s2_unb1_reset05", "wind loads about 1 N; U10 = 2.7 m/s does not move the vessel at the quay", c21),
    (22, "6.1", "all", "the vessel bounces back less than 15 cm at berthing", c22),
    (23, "6.2", "s1/s2 UNB1", "calm: 0.1 m reset best; onshore wind: 0.5 m best", c23),
    (24, "6.2", "s1_unb2_reset05, s2_unb2_sw1_ff", "with ff, unberthing in wind is like in calm water", c24),
    (25, "6.2", "s2_unb2_sw1, s2_unb2_sw2", "without ff in wind SW1 unberths, SW2 does not (heading pi)", c25),
]


#: The thesis's numbers, where it gives one (its claims are otherwise qualitative); compared with
#: the 4th value a claim's measure returns, their ratio ours/thesis in the report.
THESIS_NUMBERS = {5: (-4.0, -1.0), 9: (2.5, -1.5), 13: 20.0, 21: 1.0, 22: 0.15}

#: Claims that agree because a parameter was chosen to hit them: ``{claim: what was chosen}``.
FITTED = {
    5: ("control.dp_omega = 0.3 rad/s (K_p,surge = 8.78 N/m) was chosen so that the 0.5 m reset gives "
        "Fig. 5.7's -4 N (docs/thesis-notes.md §7)"),
    21: ("the windage areas (docking/wind.py, CS3_WINDAGE) were calibrated so that U10 = 2.7 m/s gives "
         "Fig. 5.4's loads: the ~1 N load is fitted; that the wind does not move the berthed vessel is not"),
}

#: The test that checks each claim besides this report's measure (``docking/reproduce.py`` c<n>).
TESTS = {
    1: "test_thesis_claims.py::test_unb1_without_reset_lingers_at_the_quay",
    5: "test_thesis_claims.py::test_reset_05_gives_clearly_more_unberthing_force_than_01",
    7: "test_thesis_claims.py::test_unb2_without_reset_overshoots_the_reference_with_reset_it_does_not",
    8: "test_thesis_claims.py::test_unb2_without_reset_overshoots_the_reference_with_reset_it_does_not",
    11: "test_thesis_claims.py::test_in_wind_unb1_05_leaves_promptly_01_stays_in_x",
    12: "test_thesis_claims.py::test_in_wind_unb1_05_leaves_promptly_01_stays_in_x",
    13: "test_thesis_claims.py::test_unb2_sw1_hands_over_before_clearing_x_without_feedforward",
    14: "test_thesis_claims.py::test_unb2_sw1_hands_over_before_clearing_x_without_feedforward",
    15: "test_thesis_claims.py::test_unb2_sw2_without_feedforward_heading_pi_fails_to_leave_in_x",
    16: "test_thesis_claims.py::test_unb2_sw2_without_feedforward_heading_pi_fails_to_leave_in_x",
    17: "test_thesis_claims.py::test_unb2_sw2_heading_kept_at_90_leaves_without_feedforward",
    20: "test_thesis_claims.py::test_unb2_sw2_heading_kept_at_90_leaves_without_feedforward",
    22: "test_thesis_claims.py::test_berthing_bounces_less_than_15_cm",
    24: "test_thesis_claims.py::test_feedforward_makes_windy_unberthing_like_calm",
}

VERDICTS = ("agree", "agree (fitted)", "partial", "disagree")


def _verdict(num, ok):
    if ok == "partial":
        return "partial"
    if not ok:
        return "disagree"
    return "agree (fitted)" if num in FITTED else "agree"


def _num_text(v):
    if v is None:
        return "-"
    if isinstance(v, tuple):
        return " / ".join(f"{x:+.3g}" for x in v)
    return f"{v:.3g}"


def _ratio(ours, thesis):
    if ours is None or thesis is None:
        return "-"
    o = ours if isinstance(ours, tuple) else (ours,)
    t = thesis if isinstance(thesis, tuple) else (thesis,)
    return " / ".join(f"{a / b:.2f}" for a, b in zip(o, t))


#: Thesis-literal default against the option we kept (or used before issue 10), side by side:
#: (what, case, literal overrides, ours overrides, metrics shown).
LITERAL_VS_OURS = [
    ("bias clock (4.4): from arrival at the quay (literal, default) vs from the berthing switch with "
     "T = 25 s (ours before issue 10, T fitted to the 15 cm bounce)", "s1_unb1_reset05",
     {}, {"berthing.bias_clock": "switch", "berthing.ramp_time": 25.0}, ("impact_speed", "max_bounce")),
    ("bias clock from the berthing switch with T = 10 s", "s1_unb1_reset05",
     {}, {"berthing.bias_clock": "switch"}, ("impact_speed", "max_bounce")),
    ("quayside force: constant (4.3) (literal, berthing.hold = false) vs holding (ours, default); offshore "
     "wind 5 m/s from the north", "s2_unb1_reset05",
     {"berthing.hold": False, "wind.speed": 5.0, "wind.direction_from": 0.0},
     {"wind.speed": 5.0, "wind.direction_from": 0.0}, ("max_bounce", "recontact_speed", "hold_lost")),
    ("UNB2: -tau_b (4.8) (literal, unberthing.keep_compensation = false) vs keeping the compensation of "
     "the load at berthing (ours, section 4.5's intent, default); wind on from t = 0", "s2_unb2_sw2_ff",
     {"wind.onset": 0.0, "unberthing.keep_compensation": False}, {"wind.onset": 0.0},
     ("slide_distance", "aborted", "clear_duration")),
    ("reset target: the fixed secondary reference (literal, unberthing.reset_from = quay) vs from the "
     "actual pose (ours, default), with the constant force and 5 m/s offshore wind", "s2_unb1_reset05",
     {"unberthing.reset_from": "quay", "berthing.hold": False, "wind.speed": 5.0, "wind.direction_from": 0.0},
     {"berthing.hold": False, "wind.speed": 5.0, "wind.direction_from": 0.0},
     ("recontact_speed", "max_thrust_utilisation")),
]


def _metric_text(res, k):
    v = res.metrics.get(k)
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    return f"{v:.3g}"


@dataclass
class Reproduction:
    """What :func:`reproduce` wrote and found.

    Attributes
    ----------
    report : str
        Path of the Markdown report in the output folder.
    docs : str or None
        Path of the tracked copy it also wrote (``docs=``), else None.
    agree, total : int
        Claims that agree *without fitting*, claims measured.
    fitted, partial : int
        Claims that agree because a parameter was chosen for them; claims that agree in shape but
        are off by a factor.
    disagree : list of str
        ``"#n (fig. f) <verdict>: claim"`` of each claim that does not agree without fitting.
    """

    report: str
    docs: str | None
    agree: int
    total: int
    disagree: list = field(default_factory=list)
    fitted: int = 0
    partial: int = 0

    def __fspath__(self):
        return self.report

    def __str__(self):
        return self.report


def reproduce(out="out/reproduction", docs=None, figures=True, runner=None):
    """Run every thesis case, save its overview figure, and write the Markdown report.

    Parameters
    ----------
    out : str
        Output folder: the report ``out/reproduction.md`` and the figures ``out/<case>.png``.
    docs : str, optional
        Also write the report here (``docking reproduce --update-docs`` passes
        ``docs/reproduction.md``, the tracked copy); default: only the output folder.
    figures : bool
        Draw the overview figure of every case.
    runner : callable, optional
        ``runner(name)`` runs one shipped case (default :func:`docking.api.run`; the tests pass a
        cached one).

    Returns
    -------
    Reproduction
        The paths written and the claim tally (``os.fspath`` of it is the report's path).
    """
    runner = runner or run
    os.makedirs(out, exist_ok=True)
    t0 = time.perf_counter()
    # the thesis's cases only (s1_*, s2_*, as tests/docking/regression_metrics.py); ferry_shuttle
    # runs another controller (docking/ferry.py)
    runs = {name: runner(name) for name, _ in list_scenarios() if name.startswith(("s1_", "s2_"))}
    runs["s1_unb2_reset05_sw2"] = run("s1_unb2_reset05", {"unberthing.switch": "SW2"})
    wall = time.perf_counter() - t0
    if figures:
        from . import plots
        for name, res in runs.items():
            plots.save(plots.plot_overview(res), os.path.join(out, f"{name}.png"))
    rows, disagree = [], []
    count = dict.fromkeys(VERDICTS, 0)
    for num, fig, scen, claim, fn in CLAIMS:
        out_ = fn(runs)
        measured, ok, note = out_[:3]
        ours = out_[3] if len(out_) > 3 else None
        v = _verdict(num, ok)
        count[v] += 1
        if v != "agree":
            disagree.append(f"#{num} (fig. {fig}) {v}: {claim}")
        if num in FITTED:
            note = (note + "; " if note else "") + "fitted: " + FITTED[num]
        th = THESIS_NUMBERS.get(num)
        test = TESTS.get(num, "")
        test = f"`c{num}`" + (f", `tests/docking/{test}`" if test else "")
        shown = v if v == "agree" else f"**{v}**"
        rows.append(f"| {num} | {fig} | `{scen}` | {claim} | {_num_text(th)} | {measured} | {_ratio(ours, th)} | "
                    f"{shown} | {test} | {note} |")
    agree = count["agree"]
    side = []
    for what, name, lit, ours_o, keys in LITERAL_VS_OURS:
        a_, b_ = run(name, lit), run(name, ours_o)
        side.append(f"| {what} | `{name}` | " + "; ".join(f"{k} {_metric_text(a_, k)}" for k in keys) + " | "
                    + "; ".join(f"{k} {_metric_text(b_, k)}" for k in keys) + " |")
    cases = []
    for name, res in runs.items():
        m = res.metrics
        f = lambda v, d=1: "-" if v is None else f"{v:.{d}f}"   # noqa: E731
        cases.append(f"| `{name}` | {'yes' if res.success else 'no: ' + str(res.failed_criterion)} | "
                     f"{f(m['berthing_time'])} | {f(m['impact_speed'], 3)} | {f(m['max_bounce'], 3)} | "
                     f"{f(m['unberthing_start'])} | {f(m['handover_time'])} | {f(m['clear_duration'])} | "
                     f"{'yes' if m['recontact'] else 'no'} | {m['max_thrust_utilisation']:.0%} | "
                     f"{res.wall_time_s:.2f} |")
    text = f"""# Reproduction of Steinsvik (2019), section 5.3

Generated by `docking reproduce --update-docs` (docking/reproduce.py): every thesis case run with the
shipped scenarios (`docking list`), each claim of section 5.3 (and 6.1-6.2) measured from
the runs. **{agree} of {len(CLAIMS)} claims agree without fitting**; {count['agree (fitted)']} more agree
because a parameter was chosen to hit them ("fitted"), {count['partial']} are partial (the shape
agrees, a number is off by a factor) and {count['disagree']} disagree. Figures: `{out}/<case>.png`
(`docking run <case> --plot <case>.png` draws one). {len(runs)} runs took {wall:.1f} s.

What differs from the thesis's simulator, and why the numbers are not the thesis's:

* **Vessel.** Cybership 3's hydrodynamic matrices are not published; we use Fossen's linear
  supply-ship model scaled to CS3's mass and length (docking/vessel.py). It is quicker in surge
  than in sway, which is behind the disagreements below (claims 6, 14).
* **Tuning.** The thesis gives no gains, reference-model frequencies or bias ramp time; ours
  (docs/thesis-notes.md §7) berth at 133 s, so the wind at 180 s finds the vessel at the quay as
  in the thesis, and give the UNB1 reset forces of Fig. 5.7 (claim 5: fitted).
* **Thesis-literal by default** where the thesis is explicit: the bias clock (4.4) starts when the
  vessel is at the quay (the first time its measured position is at a wall), and the bias is 10 %
  of the vessel's maximum force towards each wall (section 4.2.2; 1 N for the cs3). The ramp time
  T is ours (10 s). Our additions are named options (`docking keys berthing`, `unberthing`,
  `abort`): holding against the load at the quay, a reset from the actual pose, UNB2 keeping the
  compensation of the load at berthing, and a safe abort; literal and ours side by side below.
* **Ideal states** (the thesis uses MCSim's observer): `control.observer = true` runs ours.
* **Signs.** The wind feed-forward (4.9) is implemented with the physically right sign
  (docs/thesis-notes.md, A11); the DP yaw channel stays active at the quay and in UNB2 (A10).
* **Quay.** The thesis's step force (2.8)-(2.10), with its Filippov sliding made explicit
  (docking/quay.py), so a vessel dragged along the quay is a failure with a cause, not a crash;
  a vessel pushed into the corner rests on both walls where the alternating impacts would
  otherwise accumulate (docking/contact/step.py, corner rule; it does not act in the thesis cases).

## Claims

Verdicts: **agree** (without fitting), **agree (fitted)**, **partial**, **disagree**. "thesis #" is
the thesis's number where it gives one; "ours/thesis" their ratio. "test": the measure in
docking/reproduce.py (`c<n>`) and the pytest test that checks the claim, where there is one.

| # | fig. | case | thesis | thesis # | measured | ours/thesis | verdict | test | note |
|---|---|---|---|---|---|---|---|---|---|
""" + "\n".join(rows) + """

## Literal and ours

| choice | case | thesis-literal | ours |
|---|---|---|---|
""" + "\n".join(side) + """

## Cases

| case | success | berthing s | impact m/s | bounce m | departure s | hand-over s | clear after s | re-contact | peak thrust | wall s |
|---|---|---|---|---|---|---|---|---|---|---|
""" + "\n".join(cases) + "\n"
    report = os.path.join(out, "reproduction.md")
    with open(report, "w", encoding="utf-8") as fh:
        fh.write(text)
    if docs is not None:
        os.makedirs(os.path.dirname(docs) or ".", exist_ok=True)
        with open(docs, "w", encoding="utf-8") as fh:
            fh.write(text)
    return Reproduction(report, docs, agree, len(CLAIMS), disagree, count["agree (fitted)"], count["partial"])
