"""Campaigns: one base scenario swept over axes, run in parallel, results in SQLite.

A :class:`Campaign` is a base scenario (a shipped scenario name or a TOML file)
plus :class:`Axis` objects over dotted scenario keys (``wind.speed``,
``unberthing.method``, ...) and ``fixed`` overrides common to every run. Its
runs are the Cartesian product of the axes (axes that share a ``group`` are
zipped instead: they vary together, e.g. a Monte-Carlo sample of speed and
direction).

:func:`run_campaign` (or the lower-level :func:`run_tasks`, which takes an explicit
list of override dicts) runs every point through a run function with the
signature of :func:`docking.api.run_json` -- on local processes
(:class:`concurrent.futures.ProcessPoolExecutor`), in-process (``workers=0``),
or on Dask's distributed scheduler (``scheduler="tcp://..."``, a
``distributed.Client``, or ``dask_local=N`` for a ``LocalCluster``). Each run
is written to a SQLite database the moment it finishes (one transaction per
row, WAL journal), under a key that hashes the base scenario and the resolved
overrides. Running the same campaign again skips every key already in the
database: an interrupted campaign (Ctrl-C, SIGKILL, a lost cluster) resumes
where it stopped and loses no finished run. A run that raises is recorded
with its exception type, message and traceback and never stops the campaign.

:func:`load_results` returns the rows as a list of dicts, :func:`to_pandas` as a
``pandas.DataFrame`` (pandas is optional). See ``docs/campaigns.md``.
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import itertools
import json
import math
import multiprocessing
import os
import pickle
import re
import socket
import sqlite3
import sys
import threading
import time
import tomllib
import traceback
import uuid
from collections import Counter, deque
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from .errors import ConfigError

__all__ = ["Axis", "Campaign", "CampaignSummary", "run_campaign", "run_tasks", "run_key",
           "load_results", "to_pandas", "SCHEMA_VERSION"]

#: Version of the database layout written by this module (table ``meta``).
SCHEMA_VERSION = 1

_KEY_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")
_RANDOM_KINDS = ("integers", "uniform", "choices")
_STATUSES = ("ok", "failed", "error")
_MAX_WORKER_DEATHS = 3            # a task in flight when a worker died this often is recorded as an error


# ------------------------------------------------------------------------------------------
# values and keys
# ------------------------------------------------------------------------------------------
def _check_key(key):
    if not isinstance(key, str) or not _KEY_RE.match(key):
        raise ConfigError(str(key), "not a dotted scenario key (like wind.speed: names of letters, "
                                    "digits and _ joined by dots)")
    return key


def _check_value(key, v):
    """A value a scenario key can take: bool, int, finite float, str, or a list of those."""
    if hasattr(v, "item") and not isinstance(v, (list, tuple, str)):
        try:
            v = v.item()                                  # numpy scalar
        except (TypeError, ValueError):
            pass
    if isinstance(v, bool) or isinstance(v, int) or isinstance(v, str):
        return v
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ConfigError(key, f"values must be finite, got {v!r}")
        return v
    if isinstance(v, (list, tuple)) or (hasattr(v, "tolist") and not isinstance(v, str)):
        seq = v.tolist() if hasattr(v, "tolist") else v
        return [_check_value(key, x) for x in seq]
    raise ConfigError(key, f"values must be numbers, booleans, strings or lists of them, got {v!r}")


def _canonical(v):
    """A form of a value for hashing: 2 and 2.0 are the same run, list order matters."""
    if isinstance(v, bool) or isinstance(v, str):
        return v
    if isinstance(v, int):
        return v if abs(v) >= 2 ** 53 else int(v)
    if isinstance(v, float):
        if v.is_integer() and abs(v) < 2 ** 53:
            return int(v)
        return v
    if isinstance(v, (list, tuple)):
        return [_canonical(x) for x in v]
    return v


def _is_path(base):
    s = str(base)
    return s.endswith(".toml") or os.sep in s or "/" in s


def _base_identity(base):
    """What a run key knows of the base scenario: its name or file, and its file's content hash.

    Editing the scenario file changes the identity, so results of the old file are not
    taken for results of the new one.
    """
    s = str(base)
    if _is_path(s):
        p = Path(s)
        if not p.is_file():
            raise ConfigError("campaign.base", f"no such scenario file: {s}")
        return f"file:{p.name}:sha256:{hashlib.sha256(p.read_bytes()).hexdigest()}"
    try:
        p = resources.files("docking") / "scenarios" / f"{s}.toml"
        if p.is_file():
            return f"name:{s}:sha256:{hashlib.sha256(p.read_bytes()).hexdigest()}"
    except (ModuleNotFoundError, OSError):                 # pragma: no cover
        pass
    return f"name:{s}"


def run_key(base, overrides, *, base_id=None):
    """The stable key of one run: 32 hex digits of SHA-256 over base identity and overrides.

    The overrides are hashed in a canonical form (sorted keys, ``2 == 2.0``), so the key
    does not depend on dict order, on the Python process, or on the machine.
    ``base_id`` (default: computed from ``base``) lets callers hash the file once.
    """
    if base_id is None:
        base_id = _base_identity(base)
    payload = json.dumps({"base": base_id, "overrides": {k: _canonical(v) for k, v in overrides.items()}},
                         sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    return hashlib.sha256(payload.encode()).hexdigest()[:32]


# ------------------------------------------------------------------------------------------
# seeded samples that do not depend on numpy's version
# ------------------------------------------------------------------------------------------
def _u64(seed, key, i, attempt=0):
    h = hashlib.blake2b(f"docking.campaign:{seed}:{key}:{i}:{attempt}".encode(), digest_size=8)
    return int.from_bytes(h.digest(), "little")


def _unit(seed, key, i):
    """A float in [0, 1) with 53 random bits, a pure function of (seed, key, i)."""
    return (_u64(seed, key, i) >> 11) * 2.0 ** -53


def _integer(seed, key, i, lo, hi):
    """An integer uniform on [lo, hi] (both included), by rejection: no modulo bias."""
    m = hi - lo + 1
    limit = (2 ** 64 // m) * m
    attempt = 0
    while True:
        x = _u64(seed, key, i, attempt)
        if x < limit:
            return lo + x % m
        attempt += 1                                       # pragma: no cover (p < m / 2**64)


# ------------------------------------------------------------------------------------------
# Axis
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Axis:
    """One swept scenario key: an explicit grid of values, or ``n`` seeded random samples.

    Build with :meth:`grid`, :meth:`linspace`, :meth:`random` or :meth:`uniform`.
    Random samples are a pure function of ``(seed, key, index)`` (BLAKE2 hashing, not
    numpy's generator), so they are the same on every machine and version, and a
    larger ``n`` keeps the first samples: growing a campaign re-uses the runs done.

    Attributes
    ----------
    key : str
        Dotted scenario key, e.g. ``"wind.speed"``.
    kind : str
        ``"grid"``, ``"integers"``, ``"uniform"`` or ``"choices"``.
    spec : tuple
        Grid values; ``(low, high)`` for integers/uniform; the choices for choices.
    n, seed : int or None
        Number of samples and seed (random kinds only).
    group : str or None
        Axes with the same group are zipped (equal lengths required); ``None``: own group.
    """

    key: str
    kind: str
    spec: tuple
    n: int | None = None
    seed: int | None = None
    group: str | None = None

    def __post_init__(self):
        _check_key(self.key)
        k = self.key
        if self.group is not None and not (isinstance(self.group, str) and self.group):
            raise ConfigError(k, f"axis group must be a non-empty string, got {self.group!r}")
        if self.kind == "grid":
            if len(self.spec) == 0:
                raise ConfigError(k, "axis needs at least one value")
            return
        if self.kind not in _RANDOM_KINDS:
            raise ConfigError(k, f"axis kind must be one of grid, {', '.join(_RANDOM_KINDS)}; got {self.kind!r}")
        if isinstance(self.n, bool) or not isinstance(self.n, int) or self.n < 1:
            raise ConfigError(k, f"random axis needs n >= 1 samples, got {self.n!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(k, f"random axis needs an integer seed >= 0, got {self.seed!r}")
        if self.kind == "choices":
            if len(self.spec) == 0:
                raise ConfigError(k, "random choices need at least one value")
            return
        if len(self.spec) != 2:
            raise ConfigError(k, f"{self.kind} needs (low, high), got {list(self.spec)!r}")
        lo, hi = self.spec
        if self.kind == "integers":
            if not all(isinstance(b, int) and not isinstance(b, bool) for b in (lo, hi)) or lo > hi:
                raise ConfigError(k, f"integers needs integer bounds low <= high, got {list(self.spec)!r}")
        else:
            if not all(isinstance(b, (int, float)) and not isinstance(b, bool) for b in (lo, hi)) \
                    or not (math.isfinite(lo) and math.isfinite(hi)) or not lo < hi:
                raise ConfigError(k, f"uniform needs finite bounds low < high, got {list(self.spec)!r}")

    # constructors ---------------------------------------------------------------------
    @classmethod
    def grid(cls, key, values, *, group=None):
        """Explicit values, in the given order (any iterable: list, range, numpy array)."""
        _check_key(key)
        if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
            raise ConfigError(key, f"axis values must be a list, got {values!r}")
        return cls(key, "grid", tuple(_check_value(key, v) for v in values), group=group)

    @classmethod
    def linspace(cls, key, low, high, n, *, group=None):
        """``n`` evenly spaced floats from ``low`` to ``high``, both included."""
        _check_key(key)
        lo, hi = (float(_check_value(key, b)) for b in (low, high))
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ConfigError(key, f"linspace needs n >= 1, got {n!r}")
        vals = [lo] if n == 1 else [lo + (hi - lo) * i / (n - 1) for i in range(n)]
        if n > 1:
            vals[-1] = hi
        return cls(key, "grid", tuple(vals), group=group)

    @classmethod
    def random(cls, key, n, seed, *, integers=None, uniform=None, choices=None, group=None):
        """``n`` seeded samples: ``integers=(lo, hi)`` (both included), ``uniform=(lo, hi)``
        (floats) or ``choices=[...]`` (uniform over the list). Samples may repeat; a
        repeated point is one run."""
        given = [(name, v) for name, v in (("integers", integers), ("uniform", uniform),
                                           ("choices", choices)) if v is not None]
        if len(given) != 1:
            raise ConfigError(str(key), "random axis needs exactly one of integers=(lo, hi), "
                                        "uniform=(lo, hi), choices=[...]")
        kind, spec = given[0]
        _check_key(key)
        if isinstance(spec, (str, bytes)) or not hasattr(spec, "__iter__"):
            raise ConfigError(key, f"{kind} must be a list, got {spec!r}")
        return cls(key, kind, tuple(_check_value(key, v) for v in spec), n=n, seed=seed, group=group)

    @classmethod
    def uniform(cls, key, low, high, n, seed, *, group=None):
        """``n`` seeded floats uniform on [low, high)."""
        return cls.random(key, n, seed, uniform=(low, high), group=group)

    # expansion ------------------------------------------------------------------------
    @property
    def values(self):
        """The axis's values as a list (random kinds: the ``n`` samples)."""
        if self.kind == "grid":
            return list(self.spec)
        if self.kind == "uniform":
            lo, hi = (float(b) for b in self.spec)
            return [lo + (hi - lo) * _unit(self.seed, self.key, i) for i in range(self.n)]
        if self.kind == "integers":
            lo, hi = self.spec
            return [_integer(self.seed, self.key, i, lo, hi) for i in range(self.n)]
        m = len(self.spec)
        return [self.spec[_integer(self.seed, self.key, i, 0, m - 1)] for i in range(self.n)]

    def __len__(self):
        return len(self.spec) if self.kind == "grid" else self.n

    # TOML/dict form ---------------------------------------------------------------------
    def to_dict(self):
        d = {"key": self.key}
        if self.kind == "grid":
            d["values"] = list(self.spec)
        else:
            d["random"] = {self.kind: list(self.spec), "n": self.n, "seed": self.seed}
        if self.group is not None:
            d["group"] = self.group
        return d

    @classmethod
    def from_dict(cls, d, where="axis"):
        """From a ``[[axis]]`` table: ``key`` and one of ``values``, ``linspace = [lo, hi, n]``,
        ``range = [start, stop, step]`` (stop excluded), ``random = {n, seed, integers |
        uniform | choices}``; optional ``group``."""
        if not isinstance(d, dict):
            raise ConfigError(where, f"must be a table, got {d!r}")
        allowed = ("key", "values", "linspace", "range", "random", "group")
        for f in d:
            if f not in allowed:
                raise ConfigError(f"{where}.{f}", f"unknown field; allowed: {', '.join(allowed)}")
        if "key" not in d:
            raise ConfigError(f"{where}.key", "missing")
        key, group = d["key"], d.get("group")
        _check_key(key)
        forms = [f for f in ("values", "linspace", "range", "random") if f in d]
        if len(forms) != 1:
            raise ConfigError(key, f"{where} needs exactly one of values, linspace, range, random")
        form, spec = forms[0], d[forms[0]]
        if form == "values":
            return cls.grid(key, spec, group=group)
        if form == "linspace":
            if not isinstance(spec, list) or len(spec) != 3:
                raise ConfigError(key, f"linspace must be [low, high, n], got {spec!r}")
            return cls.linspace(key, *spec, group=group)
        if form == "range":
            if not isinstance(spec, list) or len(spec) not in (2, 3) or not all(
                    isinstance(x, int) and not isinstance(x, bool) for x in spec) or (len(spec) == 3 and spec[2] == 0):
                raise ConfigError(key, f"range must be [start, stop] or [start, stop, step] of integers "
                                       f"(step != 0), got {spec!r}")
            return cls.grid(key, range(*spec), group=group)
        if not isinstance(spec, dict):
            raise ConfigError(key, f"random must be a table {{n, seed, integers|uniform|choices}}, got {spec!r}")
        r_allowed = ("n", "seed", *_RANDOM_KINDS)
        for f in spec:
            if f not in r_allowed:
                raise ConfigError(key, f"random.{f}: unknown field; allowed: {', '.join(r_allowed)}")
        return cls.random(key, spec.get("n"), spec.get("seed"), integers=spec.get("integers"),
                          uniform=spec.get("uniform"), choices=spec.get("choices"), group=group)


# ------------------------------------------------------------------------------------------
# Campaign
# ------------------------------------------------------------------------------------------
def _flatten(d, prefix=""):
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


@dataclass(frozen=True)
class Campaign:
    """A base scenario, axes to sweep and fixed overrides.

    Parameters
    ----------
    base : str or path
        Shipped scenario name (``"s2_unb2_sw1_ff"``) or a scenario TOML file (stored
        as an absolute path: workers must see the same file system).
    axes : sequence of Axis
        Product over axes in the given order (the first varies slowest); axes sharing a
        ``group`` are zipped and take the place of the group's first axis.
    fixed : dict
        ``{dotted key: value}`` applied to every run (nested dicts are flattened).
    name : str, optional
        Shown on the progress bar and stored with each row (default: ``"campaign"``).
    description : str, optional
    """

    base: str
    axes: tuple = ()
    fixed: dict = field(default_factory=dict)
    name: str = "campaign"
    description: str = ""

    def __post_init__(self):
        base = self.base
        if isinstance(base, os.PathLike):
            base = os.fspath(base)
        if not isinstance(base, str) or not base:
            raise ConfigError("campaign.base", f"must be a scenario name or a TOML file, got {self.base!r}")
        if _is_path(base):
            base = str(Path(base).expanduser().resolve())
        object.__setattr__(self, "base", base)
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError("campaign.name", f"must be a non-empty string, got {self.name!r}")
        axes = tuple(self.axes)
        for a in axes:
            if not isinstance(a, Axis):
                raise ConfigError("campaign.axes", f"must be Axis objects, got {a!r}")
        object.__setattr__(self, "axes", axes)
        if not isinstance(self.fixed, dict):
            raise ConfigError("campaign.fixed", f"must be a table of dotted keys, got {self.fixed!r}")
        fixed = {_check_key(k): _check_value(k, v) for k, v in _flatten(self.fixed).items()}
        object.__setattr__(self, "fixed", fixed)
        seen = set(fixed)
        for a in axes:
            if a.key in seen:
                raise ConfigError(a.key, "appears twice (in two axes, or in an axis and in fixed)")
            seen.add(a.key)
        for k in seen:                                     # 'wind' and 'wind.speed' cannot both be set
            parts = k.split(".")
            for i in range(1, len(parts)):
                if ".".join(parts[:i]) in seen:
                    raise ConfigError(k, f"conflicts with key {'.'.join(parts[:i])!r} (a table cannot be a value)")
        for g, members in self._groups():
            lens = {len(a) for a in members}
            if len(lens) > 1:
                raise ConfigError(members[0].key, f"axes of group {g!r} must have equal lengths to be zipped, "
                                                  f"got {', '.join(f'{a.key}: {len(a)}' for a in members)}")

    def _groups(self):
        groups, order = {}, []
        for i, a in enumerate(self.axes):
            g = a.group if a.group is not None else ("\0axis", i)
            if g not in groups:
                groups[g] = []
                order.append(g)
            groups[g].append(a)
        return [(g, groups[g]) for g in order]

    def __len__(self):
        n = 1
        for _, members in self._groups():
            n *= len(members[0])
        return n

    def tasks(self):
        """Every run's overrides ``{dotted key: value}`` (fixed first, then the axes), in order."""
        blocks = []
        for _, members in self._groups():
            cols = [a.values for a in members]
            blocks.append([tuple(zip((a.key for a in members), vals)) for vals in zip(*cols)])
        out = []
        for combo in itertools.product(*blocks):
            ov = dict(self.fixed)
            for pairs in combo:
                ov.update(pairs)
            out.append(ov)
        return out

    # TOML/dict form ---------------------------------------------------------------------
    def to_dict(self):
        c = {"name": self.name, "base": self.base}
        if self.description:
            c["description"] = self.description
        return {"campaign": c, "fixed": dict(self.fixed), "axis": [a.to_dict() for a in self.axes]}

    @classmethod
    def from_dict(cls, d, source_dir=None):
        """From the dict of a campaign TOML file; a relative ``base`` path is taken from ``source_dir``."""
        if not isinstance(d, dict):
            raise ConfigError("campaign", f"must be a table, got {d!r}")
        for f in d:
            if f not in ("campaign", "fixed", "axis"):
                raise ConfigError(f, "unknown table; allowed: [campaign], [fixed], [[axis]]")
        c = d.get("campaign")
        if not isinstance(c, dict):
            raise ConfigError("campaign", "missing [campaign] table with base = <scenario name or file>")
        for f in c:
            if f not in ("name", "base", "description"):
                raise ConfigError(f"campaign.{f}", "unknown field; allowed: name, base, description")
        if "base" not in c:
            raise ConfigError("campaign.base", "missing")
        base = c["base"]
        if isinstance(base, str) and _is_path(base) and source_dir is not None and not os.path.isabs(base):
            base = str(Path(source_dir) / base)
        axes = d.get("axis", [])
        if not isinstance(axes, list):
            raise ConfigError("axis", "must be an array of tables [[axis]]")
        return cls(base=base, axes=tuple(Axis.from_dict(a, f"axis[{i}]") for i, a in enumerate(axes)),
                   fixed=d.get("fixed", {}), name=c.get("name", "campaign"), description=c.get("description", ""))

    @classmethod
    def from_toml(cls, path):
        """Read a campaign file (see ``docs/campaigns.md`` for the format)."""
        p = Path(path)
        try:
            data = tomllib.loads(p.read_text())
        except FileNotFoundError:
            raise ConfigError("campaign", f"no such file: {p}") from None
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(str(p), f"is not valid TOML: {exc}") from None
        return cls.from_dict(data, source_dir=p.parent)

    def to_toml(self, path=None):
        """The campaign as TOML text; also written to ``path`` if given. ``from_toml`` reads it back equal."""
        d = self.to_dict()
        lines = ["[campaign]"] + [f"{k} = {_toml(v)}" for k, v in d["campaign"].items()]
        if d["fixed"]:
            lines += ["", "[fixed]"] + [f"{k} = {_toml(v)}" for k, v in d["fixed"].items()]
        for a in d["axis"]:
            lines += ["", "[[axis]]"] + [f"{k} = {_toml(v)}" for k, v in a.items()]
        text = "\n".join(lines) + "\n"
        if path is not None:
            Path(path).write_text(text)
        return text


def _toml(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)                                     # shortest repr: reads back bit-identical
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)           # JSON string escapes are TOML basic-string escapes
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {v!r} as TOML")        # pragma: no cover (values are checked)


# ------------------------------------------------------------------------------------------
# one run, in a worker
# ------------------------------------------------------------------------------------------
def _jsonable(x):
    """Plain JSON types; numpy scalars/arrays converted, non-finite floats -> None."""
    if x is None or isinstance(x, (bool, str)):
        return x
    if isinstance(x, int):
        return int(x)
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if hasattr(x, "tolist"):                              # numpy scalar or array
        return _jsonable(x.tolist())
    if hasattr(x, "name") and hasattr(x, "value"):         # an Enum (termination cause)
        return str(x.name)
    raise TypeError(f"result is not JSON-able: {type(x).__name__} {x!r:.80}")


def _type_name(exc):
    t = type(exc)
    return t.__qualname__ if t.__module__ == "builtins" else f"{t.__module__}.{t.__qualname__}"


def _execute(overrides, run_fn, base):
    """Run one point; never raises an Exception (a run's error becomes its record)."""
    t0, started = time.perf_counter(), time.time()
    rec = {"worker": f"{socket.gethostname()}:{os.getpid()}", "started_at": started}
    try:
        res = run_fn(base, dict(overrides))
        if not isinstance(res, dict):
            raise TypeError(f"run function returned {type(res).__name__}, expected a dict")
        res = _jsonable(res)
        rec.update(status="ok" if res.get("success") else "failed", result=res)
    except Exception as exc:                               # noqa: BLE001 -- recorded, by design
        rec.update(status="error", result=None, error_type=_type_name(exc), error=str(exc),
                   traceback=traceback.format_exc())
    rec["wall_time_s"] = time.perf_counter() - t0
    rec["finished_at"] = time.time()
    return rec


def _error_record(exc, error_type=None):
    now = time.time()
    return {"status": "error", "result": None, "error_type": error_type or _type_name(exc),
            "error": str(exc), "traceback": "".join(traceback.format_exception(exc)),
            "wall_time_s": None, "started_at": None, "finished_at": now, "worker": None}


def _watch_parent(ppid):
    """Worker initializer: exit when the campaign process is gone (e.g. SIGKILL), not idle forever."""
    def watch():
        while True:
            time.sleep(0.5)
            if os.getppid() != ppid:
                os._exit(70)
    threading.Thread(target=watch, daemon=True, name="campaign-parent-watch").start()


# ------------------------------------------------------------------------------------------
# the database
# ------------------------------------------------------------------------------------------
_BASE_COLUMNS = ("seq", "key", "campaign", "base", "params", "status", "success", "termination",
                 "failure", "jumps", "metrics", "result", "wall_time_s", "error_type", "error",
                 "traceback", "run_fn", "worker", "started_at", "finished_at")

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (name TEXT PRIMARY KEY, value TEXT);
CREATE TABLE IF NOT EXISTS campaigns (name TEXT PRIMARY KEY, spec TEXT, updated_at REAL);
CREATE TABLE IF NOT EXISTS runs (
    seq         INTEGER PRIMARY KEY AUTOINCREMENT,  -- order of writing
    key         TEXT NOT NULL UNIQUE,               -- run_key(base, params)
    campaign    TEXT,                               -- name of the campaign that ran it
    base        TEXT NOT NULL,                      -- base scenario as given (name or absolute path)
    params      TEXT NOT NULL,                      -- JSON {dotted key: value}: the overrides
    status      TEXT NOT NULL CHECK (status IN ('ok', 'failed', 'error')),
    success     INTEGER,                            -- 1/0; NULL when the run raised
    termination TEXT,
    failure     TEXT,                               -- failed criterion or numerical cause
    jumps       INTEGER,
    metrics     TEXT,                               -- JSON {name: float|null}
    result      TEXT,                               -- JSON of the whole returned dict
    wall_time_s REAL,                               -- measured around the run function call
    error_type  TEXT,                               -- exception type when status = 'error'
    error       TEXT,                               -- its message
    traceback   TEXT,
    run_fn      TEXT,                               -- module.qualname of the run function
    worker      TEXT,                               -- host:pid
    started_at  REAL,                               -- Unix time
    finished_at REAL
);
CREATE INDEX IF NOT EXISTS runs_status ON runs(status);
"""


def _connect(db, create=True):
    path = Path(db)
    if not create and not path.exists():
        raise FileNotFoundError(f"no campaign database at {path}")
    con = sqlite3.connect(str(path), timeout=60.0, isolation_level=None)   # explicit transactions
    con.execute("PRAGMA busy_timeout = 60000")
    if create:
        con.execute("PRAGMA journal_mode = WAL")
        # WAL + NORMAL: a committed row survives the process being killed; an OS crash may
        # lose the last commits (they are re-run on resume), never corrupts the file.
        con.execute("PRAGMA synchronous = NORMAL")
        con.executescript(_SCHEMA)
        row = con.execute("SELECT value FROM meta WHERE name = 'schema_version'").fetchone()
        if row is None:
            con.execute("INSERT OR IGNORE INTO meta VALUES ('schema_version', ?)", (str(SCHEMA_VERSION),))
        elif int(row[0]) != SCHEMA_VERSION:
            con.close()
            raise ConfigError("db", f"{path} has campaign schema version {row[0]}, this code writes "
                                    f"{SCHEMA_VERSION}")
    return con


def _metric_column(name):
    return f"metric_{name}" if re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", str(name)) else None


class _Store:
    """The campaign process's single writer: one committed transaction per finished run."""

    def __init__(self, db):
        self.con = _connect(db)
        self.columns = {r[1] for r in self.con.execute("PRAGMA table_info(runs)")}

    def statuses(self):
        return dict(self.con.execute("SELECT key, status FROM runs"))

    def save_campaign(self, campaign):
        self.con.execute("INSERT INTO campaigns VALUES (?, ?, ?) ON CONFLICT(name) DO UPDATE SET "
                         "spec = excluded.spec, updated_at = excluded.updated_at",
                         (campaign.name, campaign.to_toml(), time.time()))

    def write(self, key, campaign, base, params, rec, run_fn_name):
        res = rec.get("result") or {}
        metrics = res.get("metrics") if isinstance(res.get("metrics"), dict) else {}
        success = res.get("success") if rec["status"] != "error" else None
        row = {"key": key, "campaign": campaign, "base": base,
               "params": json.dumps(_jsonable(params), sort_keys=True),
               "status": rec["status"], "success": None if success is None else int(bool(success)),
               "termination": _str_or_none(res.get("termination")), "failure": _str_or_none(res.get("failure")),
               "jumps": res.get("jumps") if isinstance(res.get("jumps"), int) else None,
               "metrics": json.dumps(metrics, sort_keys=True) if rec["status"] != "error" else None,
               "result": json.dumps(res) if rec["status"] != "error" else None,
               "wall_time_s": rec.get("wall_time_s"), "error_type": rec.get("error_type"),
               "error": rec.get("error"), "traceback": rec.get("traceback"), "run_fn": run_fn_name,
               "worker": rec.get("worker"), "started_at": rec.get("started_at"),
               "finished_at": rec.get("finished_at")}
        for name, v in metrics.items():
            col = _metric_column(name)
            if col is None or not (v is None or isinstance(v, (int, float))):
                continue
            if col not in self.columns:
                self.con.execute(f'ALTER TABLE runs ADD COLUMN "{col}" REAL')
                self.columns.add(col)
            row[col] = None if v is None else float(v)
        cols = ", ".join(f'"{c}"' for c in row)
        marks = ", ".join("?" for _ in row)
        update = ", ".join(f'"{c}" = excluded."{c}"' for c in row if c != "key")
        self.con.execute("BEGIN IMMEDIATE")
        try:
            self.con.execute(f"INSERT INTO runs ({cols}) VALUES ({marks}) "
                             f"ON CONFLICT(key) DO UPDATE SET {update}", list(row.values()))
            self.con.execute("COMMIT")
        except BaseException:
            self.con.execute("ROLLBACK")
            raise

    def close(self):
        self.con.close()


def _str_or_none(v):
    return None if v is None else str(v)


# ------------------------------------------------------------------------------------------
# results
# ------------------------------------------------------------------------------------------
def load_results(db, *, keys=None, status=None, flat=False, full=False):
    """The runs in a campaign database, as a list of dicts (in the order they finished).

    Parameters
    ----------
    db : path
    keys : sequence of str, optional
        Only these run keys, in this order (missing keys skipped, repeats once), e.g.
        ``CampaignSummary.keys`` of a :func:`run_tasks` call.
    status : str or sequence of str, optional
        Only rows with this status: ``"ok"`` (ran, success), ``"failed"`` (ran, a criterion or
        the numerics failed), ``"error"`` (the run function raised).
    flat : bool
        ``False``: ``params`` and ``metrics`` are nested dicts. ``True``: one level, parameter
        keys (dotted) and metric names as columns (a metric named like a column or a
        parameter becomes ``metric.<name>``) -- a table for :func:`to_pandas` or ``csv``.
    full : bool
        Also the whole dict the run function returned (``result``: modes, config, ...).

    Each row has ``key, campaign, base, params, status, success (bool|None), termination,
    failure, jumps, metrics, wall_time_s, error_type, error, traceback, run_fn, worker,
    started_at, finished_at``.
    """
    con = _connect(db, create=False)
    try:
        con.row_factory = sqlite3.Row
        cols = [c for c in _BASE_COLUMNS if c != "seq" and (full or c != "result")]
        sel = ", ".join(cols)
        where, args = [], []
        if status is not None:
            sts = [status] if isinstance(status, str) else list(status)
            where.append(f"status IN ({', '.join('?' for _ in sts)})")
            args += sts
        sql = f"SELECT {sel} FROM runs" + (f" WHERE {' AND '.join(where)}" if where else "") + " ORDER BY seq"
        rows = [dict(r) for r in con.execute(sql, args)]
    finally:
        con.close()
    for r in rows:
        r["params"] = json.loads(r["params"])
        r["metrics"] = json.loads(r["metrics"]) if r["metrics"] is not None else {}
        r["success"] = None if r["success"] is None else bool(r["success"])
        if full:
            r["result"] = json.loads(r["result"]) if r["result"] is not None else None
    if keys is not None:
        by_key = {r["key"]: r for r in rows}
        seen, ordered = set(), []
        for k in keys:
            if k in by_key and k not in seen:
                seen.add(k)
                ordered.append(by_key[k])
        rows = ordered
    if flat:
        rows = [_flat_row(r) for r in rows]
    return rows


def _flat_row(r):
    out = {k: v for k, v in r.items() if k not in ("params", "metrics", "traceback", "result")}
    for k, v in r["params"].items():
        out[k if k not in out else f"param.{k}"] = v
    for k, v in r["metrics"].items():
        out[k if k not in out else f"metric.{k}"] = v
    return out


def to_pandas(db, **kwargs):
    """:func:`load_results` (``flat=True``) as a ``pandas.DataFrame``; needs pandas installed."""
    try:
        import pandas as pd
    except ImportError:
        raise ImportError("to_pandas needs pandas (pip install pandas); load_results(db, flat=True) "
                          "gives the same table as a list of dicts") from None
    kwargs.setdefault("flat", True)
    return pd.DataFrame(load_results(db, **kwargs))


# ------------------------------------------------------------------------------------------
# running
# ------------------------------------------------------------------------------------------
@dataclass
class CampaignSummary:
    """What a :func:`run_tasks` / :func:`run_campaign` call did.

    ``total`` distinct runs (repeated points run once: ``duplicates``), of which ``skipped``
    were already in the database and ``done`` ran now: ``succeeded + failed + errored``.
    ``keys[i]`` is the run key of ``tasks[i]``.
    """

    db: str
    total: int
    skipped: int
    done: int
    succeeded: int
    failed: int
    errored: int
    duplicates: int
    wall_time_s: float
    keys: list = field(repr=False, default_factory=list)

    @property
    def remaining(self):
        return self.total - self.skipped - self.done

    def __str__(self):
        return (f"{self.total} runs: {self.skipped} skipped (already in {self.db}), {self.done} done "
                f"({self.succeeded} ok, {self.failed} failed, {self.errored} errors) in {self.wall_time_s:.1f} s")


def _default_workers():
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):                      # pragma: no cover (macOS, Windows)
        return os.cpu_count() or 1


def _fn_name(fn):
    return f"{getattr(fn, '__module__', '?')}.{getattr(fn, '__qualname__', repr(fn))}"


def _default_validate(base, overrides):
    from docking.scenario import load
    load(base, overrides)


def run_tasks(tasks, db, *, base, run_fn=None, workers=None, scheduler=None, dask_local=None,
              progress=True, retry_errors=False, campaign=None, validate=None, mp_context="spawn",
              executor=None):
    """Run a list of override dicts on one base scenario; write each finished run to ``db``.

    Parameters
    ----------
    tasks : iterable of dict
        ``{dotted key: value}`` per run. Points whose key (:func:`run_key`) is already in
        ``db`` are skipped (rows with status ``error`` too, unless ``retry_errors``).
    db : path
        SQLite file, created if missing.
    base : str or path
        Scenario name or TOML file given to the run function.
    run_fn : callable, optional
        ``run_fn(scenario, overrides) -> dict`` like :func:`docking.api.run_json` (the
        default). For process pools it must be picklable: a top-level function.
    workers : int, optional
        Local processes (default: the CPUs this process may use). ``0``: run in this
        process, one after the other (debugging, profiling).
    scheduler : str or distributed.Client, optional
        Run on Dask: a scheduler address (``"tcp://host:8786"``) or a connected Client.
    dask_local : int, optional
        Run on a ``distributed.LocalCluster`` with this many single-threaded worker processes.
    progress : bool
        A tqdm bar on stderr: runs done of those to do, ok/failed/error counts, time left.
    retry_errors : bool
        Run again the points recorded with status ``error``.
    campaign : Campaign or str, optional
        Name stored with each row (a Campaign also stores its spec in table ``campaigns``).
    validate : callable or bool, optional
        ``validate(base, overrides)`` raising ConfigError, called for every point to run
        before any runs. Default: with the default run function, the scenario loader
        (:func:`docking.scenario.load`), so a misspelt key fails at once, not once per run.
        ``False``: no check.
    executor : concurrent.futures.ProcessPoolExecutor, optional
        A pool from :func:`local_pool` to run on (and leave running) instead of starting one.
    mp_context : str
        Start method of local worker processes (default ``"spawn"``: safe with threads in
        this process, same on every OS).

    Returns
    -------
    CampaignSummary

    Raises
    ------
    ConfigError
        From ``validate``, before anything runs.
    KeyboardInterrupt
        After cancelling what has not started; every finished run is in ``db``.
    """
    t_start = time.perf_counter()
    if scheduler is not None and dask_local is not None:
        raise ConfigError("scheduler", "give scheduler or dask_local, not both")
    if dask_local is not None and (isinstance(dask_local, bool) or not isinstance(dask_local, int) or dask_local < 1):
        raise ConfigError("dask_local", f"must be a number of workers >= 1, got {dask_local!r}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 0):
        raise ConfigError("workers", f"must be an integer >= 0, got {workers!r}")
    default_fn = run_fn is None
    if default_fn:
        try:
            from docking.api import run_json as run_fn
        except ImportError as exc:
            raise ImportError(f"the default run function docking.api.run_json is not available ({exc}); "
                              "pass run_fn=") from exc
    if not callable(run_fn):
        raise TypeError(f"run_fn must be callable, got {run_fn!r}")
    if validate is None:
        validate = _default_validate if default_fn else False
    camp_name = campaign.name if isinstance(campaign, Campaign) else (campaign or "tasks")
    base = base.base if isinstance(base, Campaign) else base
    if isinstance(base, os.PathLike) or (isinstance(base, str) and _is_path(base)):
        base = str(Path(base).expanduser().resolve())
    base_id = _base_identity(base)

    # distinct points, in task order
    tasks = [{_check_key(k): _check_value(k, v) for k, v in t.items()} for t in tasks]
    keys = [run_key(base, t, base_id=base_id) for t in tasks]
    points = {}
    for k, t in zip(keys, tasks):
        points.setdefault(k, t)

    store = _Store(db)
    try:
        if isinstance(campaign, Campaign):
            store.save_campaign(campaign)
        have = store.statuses()
        todo = [(k, t) for k, t in points.items()
                if k not in have or (retry_errors and have[k] == "error")]
        skipped = len(points) - len(todo)
        if validate and todo:
            for _, t in todo:
                validate(base, t)
        counts = Counter()
        fn_name = _fn_name(run_fn)
        bar = _progress(progress, len(todo), camp_name, skipped)

        def handle(key, params, rec):
            store.write(key, camp_name, base, params, rec, fn_name)
            counts[rec["status"]] += 1
            if bar is not None:
                bar.update(1)
                bar.set_postfix(ok=counts["ok"], failed=counts["failed"], error=counts["error"],
                                left=len(todo) - sum(counts.values()), refresh=False)

        try:
            if not todo:
                pass
            elif scheduler is not None or dask_local is not None:
                _run_dask(todo, run_fn, base, scheduler, dask_local, handle, bar)
            elif workers == 0:
                for k, t in todo:
                    handle(k, t, _execute(t, run_fn, base))
            else:
                try:
                    pickle.dumps(run_fn)
                except Exception as exc:
                    raise TypeError(f"run_fn {run_fn!r} cannot be sent to worker processes ({exc}); use a "
                                    "top-level function of an importable module, or workers=0, or Dask") from None
                n = min(workers or _default_workers(), len(todo))
                _run_local(todo, run_fn, base, n, mp_context, handle, executor)
        except KeyboardInterrupt:
            if bar is not None:
                bar.close()
                bar = None
            print(f"{camp_name}: interrupted; {sum(counts.values())} runs of this call are saved in {db} "
                  f"({skipped + sum(counts.values())} of {len(points)} in all): run again to finish the rest",
                  file=sys.stderr)
            raise
        finally:
            if bar is not None:
                bar.close()
    finally:
        store.close()
    return CampaignSummary(db=str(db), total=len(points), skipped=skipped, done=sum(counts.values()),
                           succeeded=counts["ok"], failed=counts["failed"], errored=counts["error"],
                           duplicates=len(tasks) - len(points), wall_time_s=time.perf_counter() - t_start,
                           keys=keys)


def run_campaign(campaign, db, **kwargs):
    """Run (or resume) a :class:`Campaign` into the SQLite file ``db``.

    Keyword arguments are those of :func:`run_tasks` (``workers``, ``run_fn``, ``scheduler``,
    ``dask_local``, ``progress``, ``retry_errors``, ``validate``, ``mp_context``).
    Returns a :class:`CampaignSummary`.
    """
    if isinstance(campaign, (str, os.PathLike)):
        campaign = Campaign.from_toml(campaign)
    return run_tasks(campaign.tasks(), db, base=campaign.base, campaign=campaign, **kwargs)


def _progress(progress, total, name, skipped):
    if not progress:
        return None
    from tqdm.auto import tqdm
    if skipped:
        tqdm.write(f"{name}: {skipped} runs already in the database, skipped", file=sys.stderr)
    if not total:
        return None
    bar = tqdm(total=total, desc=name, unit="run", dynamic_ncols=True, smoothing=0.05)
    bar.set_postfix(ok=0, failed=0, error=0, left=total, refresh=False)
    return bar


def local_pool(workers=None, mp_context="spawn"):
    """A process pool like the one :func:`run_tasks` starts, to pass as ``executor=`` to many calls
    (e.g. the rounds of an envelope's bisection) so the workers start, and import scipy, once.
    The caller shuts it down (``with local_pool(2) as pool: ...``)."""
    ctx = multiprocessing.get_context(mp_context) if mp_context else None
    return cf.ProcessPoolExecutor(max_workers=workers or _default_workers(), mp_context=ctx,
                                  initializer=_watch_parent, initargs=(os.getpid(),))


def _run_local(todo, run_fn, base, workers, mp_context, handle, executor=None):
    """A process pool fed a window of 2 x workers tasks; a dead worker process costs its
    in-flight tasks one attempt each (recorded as errors after _MAX_WORKER_DEATHS).
    With ``executor`` (see :func:`local_pool`) that pool is used and left running, until it breaks."""
    if executor is not None and getattr(executor, "_broken", False):
        executor = None                       # a shared pool that lost a worker earlier: start afresh
    pending = deque(todo)
    deaths = Counter()
    window = 2 * (executor._max_workers if executor is not None else workers)
    while pending:
        if executor is not None:
            pool, executor = executor, None
            shared = True
        else:
            pool = local_pool(workers, mp_context)
            shared = False
        inflight = {}
        try:
            broken = False
            while (pending or inflight) and not broken:
                while pending and len(inflight) < window:
                    k, t = pending.popleft()
                    inflight[pool.submit(_execute, t, run_fn, base)] = (k, t)
                done, _ = cf.wait(inflight, return_when=cf.FIRST_COMPLETED)
                for fut in done:
                    k, t = inflight[fut]
                    try:
                        rec = fut.result()
                    except BrokenProcessPool:
                        broken = True
                        continue
                    except cf.CancelledError:              # pragma: no cover
                        continue
                    except Exception as exc:               # e.g. a task that cannot be pickled
                        rec = _error_record(exc)
                    del inflight[fut]
                    handle(k, t, rec)
            if broken:
                for fut, (k, t) in list(inflight.items()):
                    try:
                        rec = fut.result(timeout=0) if fut.done() else None
                    except Exception:
                        rec = None
                    if rec is not None:
                        handle(k, t, rec)
                        continue
                    deaths[k] += 1
                    if deaths[k] >= _MAX_WORKER_DEATHS:
                        handle(k, t, _error_record(RuntimeError(
                            f"a worker process died {deaths[k]} times while this run was in flight"),
                            error_type="WorkerDied"))
                    else:
                        pending.appendleft((k, t))
                inflight.clear()
        except BaseException:
            if not shared:
                pool.shutdown(wait=False, cancel_futures=True)
            raise
        if not shared or broken:
            pool.shutdown(wait=not broken)


def _run_dask(todo, run_fn, base, scheduler, dask_local, handle, bar):
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError as exc:
        raise ImportError("running on Dask needs dask[distributed] (pip install 'hybrid-docking[cluster]')") from exc
    own = []
    try:
        if isinstance(scheduler, Client):
            client = scheduler
        elif scheduler is not None:
            client = Client(scheduler)
            own.append(client)
        else:
            cluster = LocalCluster(n_workers=dask_local, threads_per_worker=1, processes=True,
                                   dashboard_address=":0")
            own.append(cluster)
            client = Client(cluster)
            own.append(client)
        if bar is not None and getattr(client, "dashboard_link", None):
            bar.write(f"Dask dashboard: {client.dashboard_link}")
        tag = uuid.uuid4().hex[:8]
        futs = client.map(_execute, [t for _, t in todo], run_fn=run_fn, base=base, pure=False,
                          key=[f"docking-run-{k[:16]}-{tag}" for k, _ in todo])
        by_key = {f.key: item for f, item in zip(futs, todo)}
        try:
            for fut in as_completed(futs):
                k, t = by_key.pop(fut.key)
                try:
                    rec = fut.result()
                except cf.CancelledError:                  # pragma: no cover
                    continue
                except Exception as exc:                   # KilledWorker, (de)serialisation errors
                    rec = _error_record(exc)
                fut.release()
                handle(k, t, rec)
        except BaseException:
            client.cancel([f for f in futs if f.key in by_key])
            raise
    finally:
        for obj in reversed(own):
            obj.close()
