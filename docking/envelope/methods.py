"""Method specs (``UNB1:0.5``, ``UNB2:SW1:ff``, ...), directions and speed ranges."""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError

#: The base scenario of ``docking envelope`` without one: the thesis's S2 set-up (wind at the quay).
DEFAULT_BASE = "s2_unb1_reset05"
#: The methods compared without ``--methods``: the thesis's UNB1 with a 0.5 m reset and UNB2 with SW1.
DEFAULT_METHODS = "UNB1:0.5,UNB2:SW1"


# ------------------------------------------------------------------------------------------
# methods
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Method:
    """A labelled set of scenario overrides (``label`` as given, e.g. ``"UNB1:0.5"``)."""

    label: str
    overrides: dict


_SPEC_HELP = ("UNB1:<reset m|none|adaptive[:d0]>, UNB2:<SW1|SW2>[:ff[=accuracy]][:reset=<m>], or base; "
              "extra :key=value tokens set dotted scenario keys")


def _num_token(field_, tok, what):
    try:
        v = float(tok)
    except ValueError:
        raise ConfigError(field_, f"{what} must be a number, got {tok!r} ({_SPEC_HELP})") from None
    if not math.isfinite(v) or v < 0:
        raise ConfigError(field_, f"{what} must be a finite number >= 0, got {tok!r}")
    return v


def parse_method(spec, field_="methods"):
    """A method spec string -> :class:`Method`; raises ConfigError naming ``field_``.

    =========================  ==========================================================
    ``UNB1:0.5``               UNB1, reset of the reference 0.5 m from every wall
    ``UNB1:none``              UNB1 without reset
    ``UNB1:adaptive``          UNB1 with the adaptive reset (thesis 6.2), d0 = 0.1 m
    ``UNB1:adaptive:0.2``      adaptive reset with d0 = 0.2 m
    ``UNB2:SW1``               UNB2, hand-over SW1, no wind feed-forward (reset 0.5 m)
    ``UNB2:SW2:ff``            UNB2, SW2, wind feed-forward with the true load
    ``UNB2:SW1:ff=0.8``        feed-forward reading 80 % of the load (feedforward_accuracy)
    ``base``                   the base scenario as it is (berthing, holding)
    ``...:key=value``          any further dotted scenario key, e.g. ``:berthing.bias=2``
    =========================  ==========================================================
    """
    if isinstance(spec, Method):
        return spec
    if not isinstance(spec, str) or not spec.strip():
        raise ConfigError(field_, f"must be a method spec ({_SPEC_HELP}), got {spec!r}")
    label = spec.strip()
    toks = [t.strip() for t in label.split(":")]
    head, rest = toks[0].upper(), toks[1:]
    ov = {}
    extra = []
    for t in rest:
        if "=" in t and "." in t.split("=", 1)[0]:
            extra.append(t)
    rest = [t for t in rest if t not in extra]
    if head == "BASE":
        if rest:
            raise ConfigError(field_, f"{label!r}: 'base' takes only key=value tokens, got {rest[0]!r}")
    elif head == "UNB1":
        ov.update({"unberthing.method": "UNB1", "unberthing.adaptive_reset": False})
        if not rest:
            raise ConfigError(field_, f"{label!r}: UNB1 needs a reset distance (UNB1:0.5, UNB1:none, "
                                      "UNB1:adaptive)")
        r = rest[0].lower()
        if r == "adaptive":
            ov["unberthing.adaptive_reset"] = True
            ov["unberthing.reset_distance"] = "none"
            if len(rest) > 2:
                raise ConfigError(field_, f"{label!r}: too many fields after UNB1:adaptive")
            if len(rest) == 2:
                ov["unberthing.reset_distance"] = _num_token(field_, rest[1], f"{label!r}: adaptive d0")
        else:
            if len(rest) > 1:
                raise ConfigError(field_, f"{label!r}: UNB1 takes one reset distance, got {':'.join(rest)!r}")
            ov["unberthing.reset_distance"] = "none" if r in ("none", "off") else \
                _num_token(field_, rest[0], f"{label!r}: reset distance")
    elif head == "UNB2":
        ov.update({"unberthing.method": "UNB2", "unberthing.adaptive_reset": False,
                   "unberthing.reset_distance": 0.5, "unberthing.wind_feedforward": False})
        if not rest or rest[0].upper() not in ("SW1", "SW2"):
            raise ConfigError(field_, f"{label!r}: UNB2 needs a hand-over criterion SW1 or SW2 "
                                      f"(e.g. UNB2:SW1:ff)")
        ov["unberthing.switch"] = rest[0].upper()
        for t in rest[1:]:
            tl = t.lower()
            if tl == "ff":
                ov.update({"unberthing.wind_feedforward": True, "unberthing.feedforward_accuracy": 1.0})
            elif tl.startswith("ff="):
                ov.update({"unberthing.wind_feedforward": True,
                           "unberthing.feedforward_accuracy": _num_token(field_, t[3:], f"{label!r}: ff accuracy")})
            elif tl.startswith("reset="):
                v = t[6:]
                ov["unberthing.reset_distance"] = "none" if v.lower() in ("none", "off") else \
                    _num_token(field_, v, f"{label!r}: reset distance")
            else:
                raise ConfigError(field_, f"{label!r}: unknown UNB2 field {t!r} (ff, ff=<accuracy>, reset=<m>)")
    else:
        raise ConfigError(field_, f"{label!r}: unknown method {toks[0]!r}; expected {_SPEC_HELP}")
    from ..scenario import parse_value
    for t in extra:
        k, v = t.split("=", 1)
        ov[k.strip()] = parse_value(v.strip())
    return Method(label, ov)


def parse_methods(specs):
    """A comma-separated string or a sequence of specs / Methods / ``(label, overrides)``."""
    if isinstance(specs, str):
        specs = [s for s in specs.split(",") if s.strip()]
    if isinstance(specs, Method) or (isinstance(specs, tuple) and len(specs) == 2 and isinstance(specs[1], dict)):
        specs = [specs]                     # one method on its own
    if not hasattr(specs, "__iter__") or isinstance(specs, dict):
        raise ConfigError("methods", f"must be method specs (a comma-separated string or a list of specs, "
                                     f"Methods or (label, overrides) pairs), got {type(specs).__name__}")
    specs = list(specs)
    if not specs:
        raise ConfigError("methods", "needs at least one method spec")
    out = []
    for i, s in enumerate(specs):
        if isinstance(s, tuple) and len(s) == 2:
            if not isinstance(s[0], str) or not s[0].strip():
                raise ConfigError(f"methods[{i}]", f"a (label, overrides) pair needs a label string, got {s[0]!r:.40}")
            if not isinstance(s[1], dict):
                raise ConfigError(f"methods[{i}]", f"a (label, overrides) pair needs a dict of overrides, "
                                                   f"got {type(s[1]).__name__}")
            out.append(Method(s[0], dict(s[1])))
        elif isinstance(s, Method):
            out.append(s)
        else:
            out.append(parse_method(s, f"methods[{i}]"))
    labels = [m.label for m in out]
    dup = [k for k, n in Counter(labels).items() if n > 1]
    if dup:
        raise ConfigError("methods", f"method {dup[0]!r} given twice")
    return out


_MAX_DIRECTIONS = 100_000


def parse_directions(text):
    """Directions in degrees -> list of floats.

    ``text``: a string ``"0:360:10"`` (start, stop excluded, step) or ``"0,45,90"``, or any
    iterable of numbers (list, tuple, ``range(0, 360, 10)``, numpy array)."""
    if isinstance(text, (int, float, np.number)) and not isinstance(text, bool):
        text = [text]
    if not isinstance(text, (str, bytes)) and hasattr(text, "__iter__"):
        vals = []
        for v in text:
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.number)):
                raise ConfigError("directions", f"must be numbers (degrees), got {v!r:.60}")
            vals.append(float(v))
            if len(vals) > _MAX_DIRECTIONS:
                raise ConfigError("directions", f"more than {_MAX_DIRECTIONS} directions")
    else:
        s = str(text).strip()
        try:
            if ":" in s:
                parts = [float(p) for p in s.split(":")]
                if len(parts) != 3 or not parts[2] > 0 or not parts[1] > parts[0]:
                    raise ValueError
                if not all(math.isfinite(p) for p in parts):
                    raise ValueError
                vals = None if (parts[1] - parts[0]) / parts[2] > _MAX_DIRECTIONS else \
                    list(np.arange(parts[0], parts[1] - 1e-9, parts[2]))     # counted before made
            else:
                vals = [float(p) for p in s.split(",") if p.strip()]
        except ValueError:
            raise ConfigError("directions", f"must be START:STOP:STEP (stop excluded) or a comma list of "
                                            f"degrees, got {text!r}") from None
    if vals is None:
        raise ConfigError("directions", f"{s!r} gives more than {_MAX_DIRECTIONS} directions")
    if not vals:
        raise ConfigError("directions", "needs at least one direction")
    for v in vals:
        if not (math.isfinite(v) and -360.0 <= v <= 360.0):
            raise ConfigError("directions", f"must be in [-360, 360] deg, got {v!r}")
    return [round(float(v), 6) for v in vals]


def _parse_speeds(speeds):
    if isinstance(speeds, str):
        try:
            speeds = tuple(float(p) for p in speeds.split(":"))
        except ValueError:
            raise ConfigError("speeds", f"must be LO:HI in m/s, got {speeds!r}") from None
    if not isinstance(speeds, (tuple, list, np.ndarray)) or len(speeds) != 2 or \
            not all(isinstance(v, (int, float, np.number)) and not isinstance(v, bool) for v in speeds):
        raise ConfigError("speeds", f"must be (lo, hi) in m/s, two numbers, got {speeds!r:.60}")
    lo, hi = (float(v) for v in speeds)
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi):
        raise ConfigError("speeds", f"must be 0 <= lo < hi, finite, got {speeds!r}")
    return lo, hi


