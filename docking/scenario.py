"""Scenario files (TOML) -> a validated, resolved configuration.

A scenario is a TOML file whose tables and keys are declared once, with type, unit, range, Froude
dimension, default and source, in :mod:`docking.schema`; ``docs/scenario-keys.md`` (generated from
it) and ``docking keys [TABLE]`` list them. Every key has a default (the thesis's set-up for
Cybership 3 at model scale, Steinsvik 2019 Table 5.1 and section 5.2), so a file states only what
differs. Unknown keys, wrong types and out-of-range values raise
:class:`~docking.errors.ConfigError` naming the dotted key and what is allowed.

Units: SI, with **angles in degrees** in scenario files (headings, wall angles, wind direction)
and radians inside the code.
"""

from __future__ import annotations

import copy
import math
import os
import tomllib
from collections.abc import Mapping
from importlib import resources
from pathlib import Path

from . import schema as _schema
from .errors import ConfigError
from .schema import NONE_WORDS, show_value

__all__ = ["DEFAULTS", "load", "resolve", "apply_overrides", "parse_value", "list_scenarios",
           "scenario_path", "scaled", "set_key", "get_key", "dumps", "read_toml"]

#: Every key with its default (from :mod:`docking.schema`). Nested tables mirror the TOML file.
DEFAULTS = _schema.defaults()

# keys checked first: the bounds of others depend on them
_FIRST = ("vessel.preset",)


def _flatten(d, prefix=""):
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def get_key(cfg, dotted):
    """The value of a dotted key in a nested dict."""
    node = cfg
    for part in dotted.split("."):
        node = node[part]
    return node


def _unknown(dotted):
    keys = _schema.SCHEMA
    if not dotted.strip(". "):
        return ConfigError(repr(dotted), f"is not a scenario key (an empty name); tables: "
                                         f"{', '.join(t for t in _schema.TABLES if t)}")
    if dotted in _schema.TABLES and dotted:
        return ConfigError(dotted, f"is a table; give one of its keys, e.g. {dotted}.{next(k.name.split('.', 1)[1] for k in _schema.KEYS if k.table == dotted)} = ...")
    table = dotted.split(".")[0]
    known = sorted(k for k in keys if k.startswith(table + "."))
    if known:
        hint = f"; keys of [{table}]: {', '.join(k.split('.', 1)[1] for k in known)}"
    else:
        hint = f"; tables: {', '.join(t for t in _schema.TABLES if t)}"
    return ConfigError(_cut(dotted), f"unknown scenario key{hint}")


def _cut(text, limit=80):
    """A user's text cut to ``limit`` characters, with control characters escaped (one line)."""
    text = "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in text)
    return text if len(text) <= limit else text[:limit] + f"... ({len(text)} characters)"


def set_key(cfg, dotted, value):
    """Set a dotted key in a nested dict, refusing keys the schema does not know."""
    if not isinstance(dotted, str) or dotted not in _schema.SCHEMA:
        raise _unknown(str(dotted))
    parts = dotted.split(".")
    node = cfg
    for p in parts[:-1]:
        nxt = node.setdefault(p, {})
        if not isinstance(nxt, dict):
            raise ConfigError(p, f"must be a table, got {show_value(nxt)}")
        node = nxt
    node[parts[-1]] = value


def parse_value(text):
    """A ``--set`` value: parsed as a TOML value (numbers, true/false, lists), else the string."""
    if "\n" in text or "\r" in text:
        return text
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except (tomllib.TOMLDecodeError, ValueError, RecursionError):
        return text


def parse_values(overrides):
    """``{key: value}`` with each text value read as ``--set`` reads it (:func:`parse_value`: a
    TOML value, else the text), the others as they are: what a run makes of the overrides. A
    text key (``name``, ``description``) keeps its text when TOML would read a number or a
    boolean from it (``name=2024`` is the name "2024"; a quoted ``"2024"`` reads the same)."""
    out = {}
    for k, v in overrides.items():
        if isinstance(v, str):
            parsed = parse_value(v)
            spec = _schema.SCHEMA.get(k)
            if spec is not None and spec.kind == "str" and not isinstance(parsed, str):
                parsed = v
            v = parsed
        out[k] = v
    return out


def check_overrides(overrides):
    """``overrides`` as a new dict, or ConfigError naming ``overrides`` if it is not a mapping
    (a string, a list of pairs, a number)."""
    if overrides is None:
        return {}
    if not isinstance(overrides, Mapping):
        raise ConfigError("overrides", f"must be a dict of dotted scenario keys to values "
                                       f"({{'wind.speed': 3.0}}), got {type(overrides).__name__}")
    return dict(overrides)


def apply_overrides(raw, overrides):
    """Return a copy of ``raw`` with ``{dotted key: value}`` overrides applied (values may be text)."""
    out = copy.deepcopy(raw)
    for k, v in parse_values(check_overrides(overrides)).items():
        set_key(out, k, v)
    return out


def resolve(raw):
    """Validate a raw scenario dict and fill in defaults; returns a new nested dict.

    Every key is checked by :func:`docking.schema.check_value`, then the cross-field checks of
    :func:`docking.schema.check_config` run. Raises ConfigError naming the first bad key.
    """
    if not isinstance(raw, dict):
        raise ConfigError("scenario", f"must be a table, got {type(raw).__name__}")
    flat = _flatten(raw)
    for k in flat:
        if k not in _schema.SCHEMA:
            raise _unknown(k)
    cfg = copy.deepcopy(DEFAULTS)
    for k, v in flat.items():
        set_key(cfg, k, v)
    order = list(_FIRST) + [k.name for k in _schema.KEYS if k.name not in _FIRST]
    for name in order:
        parts = name.split(".")
        node = cfg
        for p in parts[:-1]:
            node = node[p]
        node[parts[-1]] = _schema.check_value(name, node[parts[-1]], cfg)
    _schema.check_config(cfg)
    return cfg


def scaled(cfg):
    """The resolved config with its top-level ``scale`` applied (Froude), ``scale`` set to 1.

    The vessel preset and wind gust scale are handled by the closed loop; this function scales
    every dimensional number of the scenario, by the Froude dimension of its key
    (:attr:`docking.schema.Key.dim`).
    """
    lam = cfg["scale"]
    out = copy.deepcopy(cfg)
    if lam == 1.0:
        return out
    for key in _schema.KEYS:
        dim = key.dim
        if dim is None or dim == 0:
            continue
        parts = key.name.split(".")
        node = out
        for p in parts[:-1]:
            node = node[p]
        v = node[parts[-1]]
        if v is None:
            continue
        if isinstance(v, list):
            dims = dim if isinstance(dim, tuple) else (dim,) * len(v)
            node[parts[-1]] = [[y * lam ** d for y in x] if isinstance(x, list) else x * lam ** d
                               for x, d in zip(v, dims)]       # a list of points: each coordinate
        else:
            node[parts[-1]] = v * lam ** dim
    return out


def _toml_value(v):
    if v is None:
        return '"none"'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isfinite(v):
            return repr(v)
        return "nan" if v != v else ("inf" if v > 0 else "-inf")
    if isinstance(v, str):
        out = []
        for ch in v:
            if ch in '"\\':
                out.append("\\" + ch)
            elif ord(ch) < 0x20 or ord(ch) == 0x7F:
                out.append(f"\\u{ord(ch):04x}")
            else:
                out.append(ch)
        return '"' + "".join(out) + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if callable(v):                      # a controller factory given from Python: its import reference
        return _toml_value(f"{v.__module__}:{v.__qualname__}")
    raise TypeError(f"cannot write {type(v).__name__} as TOML")


def dumps(cfg):
    """A resolved scenario as TOML text, re-loadable by :func:`load` (``docking show``)."""
    lines = []
    tables = {}
    for k, v in cfg.items():
        if isinstance(v, dict):
            tables[k] = v
        else:
            lines.append(f"{k} = {_toml_value(v)}")
    for t, d in tables.items():
        lines += ["", f"[{t}]"]
        lines += [f"{k} = {_toml_value(v)}" for k, v in d.items()]
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------------------
# files
# ------------------------------------------------------------------------------------------
def _scenario_dir():
    return resources.files("docking") / "scenarios"


def list_scenarios():
    """``[(name, description), ...]`` of the scenarios shipped in ``docking/scenarios``."""
    out = []
    for p in sorted(_scenario_dir().iterdir(), key=lambda p: p.name):
        if p.name.endswith(".toml"):
            data = tomllib.loads(p.read_text())
            out.append((p.name[:-5], data.get("description", "")))
    return out


_NAME_OK = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-")


def scenario_path(name_or_path):
    """Path of a shipped scenario by name, or the given TOML file."""
    s = str(name_or_path)
    if s.endswith(".toml") or os.sep in s or (os.altsep and os.altsep in s):
        if "\0" in s:
            raise ConfigError("scenario", f"not a file name (it holds a NUL byte): {_cut(s)!r}")
        p = Path(s)
        try:
            if p.is_dir():
                raise ConfigError("scenario", f"{_cut(s)} is a folder; give a TOML file or a scenario name")
            if not p.is_file():
                if p.exists():                 # a device, a pipe, a socket (e.g. a link to /dev/zero)
                    raise ConfigError("scenario", f"{_cut(s)} is not a regular file; give a TOML file")
                raise ConfigError("scenario", f"no such file: {_cut(s)}")
        except OSError as exc:
            raise ConfigError("scenario", f"cannot read {_cut(s)}: {exc.strerror or exc}") from None
        return p
    if not s or not set(s) <= _NAME_OK or not (_scenario_dir() / f"{s}.toml").is_file():
        names = ", ".join(n for n, _ in list_scenarios())
        raise ConfigError("scenario", f"unknown scenario {_cut(s)!r}; known: {names} (or give a FILE.toml)")
    return Path(str(_scenario_dir() / f"{s}.toml"))


def read_toml(path, what="scenario"):
    """Parse a TOML file given by the user (a scenario or, ``what="campaign"``, a campaign file);
    ConfigError naming the file, in one line, for anything that is not TOML.

    The file must be UTF-8 text (TOML's encoding; a leading UTF-8 byte-order mark, as some Windows
    editors write, is skipped); a missing file, a folder, an unreadable file, a file over 10 MB, a
    UTF-16 or Latin-1 file, a binary file (NUL bytes) or invalid TOML is refused saying so.
    """
    p = Path(path)
    name = _cut(str(p), 200)
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        raise ConfigError(name, "no such file") from None
    except IsADirectoryError:
        raise ConfigError(name, f"is a folder (a directory), not a {what} file") from None
    except OSError as exc:
        raise ConfigError(name, f"cannot read: {exc.strerror or exc}") from None
    if len(data) > 10_000_000:
        raise ConfigError(name, f"is {len(data):,} bytes; a {what} file is at most 10 MB")
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise ConfigError(name, "is UTF-16 text; TOML files must be UTF-8 (save it as UTF-8)")
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]                                   # a UTF-8 byte-order mark: harmless
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(name, f"is not UTF-8 text (binary data, or another encoding such as Latin-1): "
                                f"byte 0x{data[exc.start]:02x} at offset {exc.start}; TOML files must be UTF-8"
                          ) from None
    if "\x00" in text:
        raise ConfigError(name, "contains NUL bytes: not a text file")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(name, f"is not valid TOML: {_cut(str(exc), 120)}") from None
    except RecursionError:
        raise ConfigError(name, "is not valid TOML: nested too deeply") from None


def load(name_or_path, overrides=None):
    """Read a scenario (shipped name or TOML file), apply overrides, validate; return the config."""
    if isinstance(name_or_path, dict):
        raw = copy.deepcopy(name_or_path)
    else:
        p = scenario_path(name_or_path)
        raw = read_toml(p)
        raw.setdefault("name", p.name[:-5] if p.name.endswith(".toml") else p.name)
    return resolve(apply_overrides(raw, overrides))
