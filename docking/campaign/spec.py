"""Campaign definition: scenario keys and values, run keys, seeded samples, :class:`Axis`, :class:`Campaign`."""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from ..errors import ConfigError

#: Largest number of runs a campaign may have unless its ``max_runs`` says more (a guard against
#: a typo such as ``range = [0, 100000000000]``: the number is known before anything is expanded).
DEFAULT_MAX_RUNS = 100_000

_KEY_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")
_RANDOM_KINDS = ("integers", "uniform", "choices")


# ------------------------------------------------------------------------------------------
# values and keys
# ------------------------------------------------------------------------------------------
def _short(v, limit=80):
    """``repr(v)`` cut to ``limit`` characters: an error echoes a 10,000-entry list as its start."""
    r = repr(v)
    if len(r) <= limit:
        return r
    n = f" ({len(v)} entries)" if isinstance(v, (list, tuple, dict)) else ""
    return r[:limit] + "..." + n


def _name(s):
    """A user-given name for an error message: as is when printable, else its (cut) repr."""
    s = str(s)
    return s if s.isprintable() and 0 < len(s) <= 80 else _short(s)


def _check_key(key, field="key"):
    """``key`` if it is a dotted scenario key; ConfigError otherwise (``field`` names a key that
    is not a string, e.g. ``axis[0].key``; a malformed string names itself)."""
    if not isinstance(key, str):
        raise ConfigError(field, f"must be a dotted scenario key, a string like \"wind.speed\", got "
                                 f"{_short(key)} ({type(key).__name__})")
    if not _KEY_RE.match(key):
        raise ConfigError(_name(key), "not a dotted scenario key (like wind.speed: names of letters, "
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
            raise ConfigError(key, f"values must be finite, got {_short(v)}")
        return v
    if isinstance(v, (list, tuple)) or (hasattr(v, "tolist") and not isinstance(v, str)):
        seq = v.tolist() if hasattr(v, "tolist") else v
        return [_check_value(key, x) for x in seq]
    raise ConfigError(key, f"values must be numbers, booleans, strings or lists of them, got {_short(v)}")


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

    The overrides are hashed in a canonical form (sorted keys, ``2 == 2.0``, a text value read
    as ``docking.run`` reads it: ``"3"`` is ``3``), so the key does not depend on dict order, on
    the Python process, or on the machine.
    ``base_id`` (default: computed from ``base``) lets callers hash the file once.
    """
    from ..scenario import parse_values
    return _run_key(_base_identity(base) if base_id is None else base_id, parse_values(overrides))


def _run_key(base_id, overrides):
    """:func:`run_key` of overrides whose text values are read already (:func:`docking.scenario.parse_values`)."""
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
# lazy grids: an axis knows its length without listing its values
# ------------------------------------------------------------------------------------------
class _Linspace:
    """``n`` evenly spaced floats from ``lo`` to ``hi`` (both included), computed on demand."""

    __slots__ = ("lo", "hi", "n")

    def __init__(self, lo, hi, n):
        self.lo, self.hi, self.n = float(lo), float(hi), int(n)

    def __len__(self):
        return self.n

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(self.n))]
        if i < 0:
            i += self.n
        if not 0 <= i < self.n:
            raise IndexError(i)
        if self.n == 1 or i == 0:
            return self.lo
        if i == self.n - 1:
            return self.hi
        return self.lo + (self.hi - self.lo) * i / (self.n - 1)

    def __iter__(self):
        return (self[i] for i in range(self.n))

    def __eq__(self, other):
        if isinstance(other, _Linspace):
            return (self.lo, self.hi, self.n) == (other.lo, other.hi, other.n)
        if isinstance(other, (tuple, list)):
            return len(other) == self.n and all(a == b for a, b in zip(self, other))
        return NotImplemented

    def __hash__(self):
        return hash(("linspace", self.lo, self.hi, self.n))

    def __repr__(self):
        return f"linspace({_short(self.lo)}, {_short(self.hi)}, {self.n})"


def _grid_eq(a, b):
    """Grid specs compare by their values (a range equals the tuple of its values)."""
    if type(a) is type(b):
        return a == b
    if len(a) != len(b):
        return False
    return all(x == y for x, y in zip(a, b))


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
    spec : tuple, range or linspace
        Grid values (a ``range`` and a linspace stay lazy: their length is known without
        listing them); ``(low, high)`` for integers/uniform; the choices for choices.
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

    def __eq__(self, other):
        if not isinstance(other, Axis):
            return NotImplemented
        return ((self.key, self.kind, self.n, self.seed, self.group)
                == (other.key, other.kind, other.n, other.seed, other.group)) and _grid_eq(self.spec, other.spec)

    def __hash__(self):
        return hash((self.key, self.kind, self.n, self.seed, self.group, len(self.spec)))

    def __post_init__(self):
        _check_key(self.key)
        k = self.key
        if self.group is not None and not (isinstance(self.group, str) and self.group):
            raise ConfigError(k, f"axis group must be a non-empty string, got {_short(self.group)}")
        if self.kind == "grid":
            if len(self.spec) == 0:
                raise ConfigError(k, "axis needs at least one value")
            return
        if self.kind not in _RANDOM_KINDS:
            raise ConfigError(k, f"axis kind must be one of grid, {', '.join(_RANDOM_KINDS)}; got {_short(self.kind)}")
        if isinstance(self.n, bool) or not isinstance(self.n, int) or self.n < 1:
            raise ConfigError(k, f"random axis needs n >= 1 samples, got {_short(self.n)}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(k, f"random axis needs an integer seed >= 0, got {_short(self.seed)}")
        if self.kind == "choices":
            if len(self.spec) == 0:
                raise ConfigError(k, "random choices need at least one value")
            return
        if len(self.spec) != 2:
            raise ConfigError(k, f"{self.kind} needs (low, high), got {_short(list(self.spec))}")
        lo, hi = self.spec
        if self.kind == "integers":
            if not all(isinstance(b, int) and not isinstance(b, bool) for b in (lo, hi)) or lo > hi:
                raise ConfigError(k, f"integers needs integer bounds low <= high, got {_short(list(self.spec))}")
        else:
            if not all(isinstance(b, (int, float)) and not isinstance(b, bool) for b in (lo, hi)) \
                    or not (math.isfinite(lo) and math.isfinite(hi)) or not lo < hi:
                raise ConfigError(k, f"uniform needs finite bounds low < high, got {_short(list(self.spec))}")

    # constructors ---------------------------------------------------------------------
    @classmethod
    def grid(cls, key, values, *, group=None):
        """Explicit values, in the given order (any iterable: list, range, numpy array).

        A ``range`` stays lazy: ``Axis.grid(k, range(10**11))`` costs nothing, and a campaign
        over it is refused by its run count (:data:`DEFAULT_MAX_RUNS`) before any expansion."""
        _check_key(key)
        if isinstance(values, range):
            return cls(key, "grid", values, group=group)
        if isinstance(values, (str, bytes, dict)) or not hasattr(values, "__iter__"):
            raise ConfigError(key, f"axis values must be a list, got {_short(values)}")
        return cls(key, "grid", tuple(_check_value(key, v) for v in values), group=group)

    @classmethod
    def linspace(cls, key, low, high, n, *, group=None):
        """``n`` evenly spaced floats from ``low`` to ``high``, both included."""
        _check_key(key)
        for b in (low, high):
            if isinstance(b, bool) or not isinstance(_check_value(key, b), (int, float)):
                raise ConfigError(key, f"linspace needs numbers low, high, got {_short(b)}")
        lo, hi = (float(b) for b in (low, high))
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise ConfigError(key, f"linspace needs finite low, high, got {_short(low)}, {_short(high)}")
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ConfigError(key, f"linspace needs n >= 1, got {_short(n)}")
        return cls(key, "grid", _Linspace(lo, hi, n), group=group)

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
            raise ConfigError(key, f"{kind} must be a list, got {_short(spec)}")
        return cls(key, kind, tuple(_check_value(key, v) for v in spec), n=n, seed=seed, group=group)

    @classmethod
    def uniform(cls, key, low, high, n, seed, *, group=None):
        """``n`` seeded floats uniform on [low, high)."""
        return cls.random(key, n, seed, uniform=(low, high), group=group)

    # expansion ------------------------------------------------------------------------
    @property
    def values(self):
        """The axis's values as a list (random kinds: the ``n`` samples)."""
        return [self.value(i) for i in range(len(self))]

    def value(self, i):
        """The ``i``-th value (0 <= i < len(axis)), computed without listing the others."""
        if self.kind == "grid":
            return self.spec[i]
        if self.kind == "uniform":
            lo, hi = (float(b) for b in self.spec)
            return lo + (hi - lo) * _unit(self.seed, self.key, i)
        if self.kind == "integers":
            lo, hi = self.spec
            return _integer(self.seed, self.key, i, lo, hi)
        m = len(self.spec)
        return self.spec[_integer(self.seed, self.key, i, 0, m - 1)]

    def __len__(self):
        return len(self.spec) if self.kind == "grid" else self.n

    # TOML/dict form ---------------------------------------------------------------------
    def to_dict(self):
        """The axis as a ``[[axis]]`` table of a campaign file (the inverse of :meth:`from_dict`)."""
        d = {"key": self.key}
        if isinstance(self.spec, range):
            d["range"] = [self.spec.start, self.spec.stop, self.spec.step]
        elif isinstance(self.spec, _Linspace):
            d["linspace"] = [self.spec.lo, self.spec.hi, self.spec.n]
        elif self.kind == "grid":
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
            raise ConfigError(where, f"must be a table, got {_short(d)}")
        allowed = ("key", "values", "linspace", "range", "random", "group")
        for f in d:
            if f not in allowed:
                raise ConfigError(f"{where}.{_name(f)}", f"unknown field; allowed: {', '.join(allowed)}")
        if "key" not in d:
            raise ConfigError(f"{where}.key", "missing")
        key, group = d["key"], d.get("group")
        _check_key(key, f"{where}.key")
        forms = [f for f in ("values", "linspace", "range", "random") if f in d]
        if len(forms) != 1:
            raise ConfigError(key, f"{where} needs exactly one of values, linspace, range, random")
        form, spec = forms[0], d[forms[0]]
        if form == "values":
            return cls.grid(key, spec, group=group)
        if form == "linspace":
            if not isinstance(spec, list) or len(spec) != 3:
                raise ConfigError(key, f"linspace must be [low, high, n], got {_short(spec)}")
            return cls.linspace(key, *spec, group=group)
        if form == "range":
            if not isinstance(spec, list) or len(spec) not in (2, 3) or not all(
                    isinstance(x, int) and not isinstance(x, bool) for x in spec) or (len(spec) == 3 and spec[2] == 0):
                raise ConfigError(key, f"range must be [start, stop] or [start, stop, step] of integers "
                                       f"(step != 0), got {_short(spec)}")
            return cls.grid(key, range(*spec), group=group)
        if not isinstance(spec, dict):
            raise ConfigError(key, f"random must be a table {{n, seed, integers|uniform|choices}}, got {_short(spec)}")
        r_allowed = ("n", "seed", *_RANDOM_KINDS)
        for f in spec:
            if f not in r_allowed:
                raise ConfigError(key, f"random.{_name(f)}: unknown field; allowed: {', '.join(r_allowed)}")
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
    max_runs : int, optional
        Refuse (ConfigError, at construction) a campaign of more runs than this; default
        :data:`DEFAULT_MAX_RUNS`. The count is the product of the axis lengths, known before
        any value is listed.
    """

    base: str
    axes: tuple = ()
    fixed: dict = field(default_factory=dict)
    name: str = "campaign"
    description: str = ""
    max_runs: int | None = None

    def __post_init__(self):
        base = self.base
        if isinstance(base, os.PathLike):
            base = os.fspath(base)
        if not isinstance(base, str) or not base:
            raise ConfigError("campaign.base", f"must be a scenario name or a TOML file, got {_short(self.base)}")
        if _is_path(base):
            base = str(Path(base).expanduser().resolve())
        object.__setattr__(self, "base", base)
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError("campaign.name", f"must be a non-empty string, got {_short(self.name)}")
        if isinstance(self.axes, (Axis, str, bytes, dict)) or not hasattr(self.axes, "__iter__"):
            raise ConfigError("campaign.axes", f"must be a list of Axis objects, got {_short(self.axes)}")
        axes = tuple(self.axes)
        for a in axes:
            if not isinstance(a, Axis):
                raise ConfigError("campaign.axes", f"must be Axis objects, got {_short(a)}")
        object.__setattr__(self, "axes", axes)
        if not isinstance(self.fixed, dict):
            raise ConfigError("campaign.fixed", f"must be a table of dotted keys, got {_short(self.fixed)}")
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
                raise ConfigError(members[0].key, f"axes of group {_short(g)} must have equal lengths to be zipped, "
                                                  f"got {', '.join(f'{a.key}: {len(a)}' for a in members)}")
        mr = self.max_runs
        if mr is not None and (isinstance(mr, bool) or not isinstance(mr, int) or mr < 1):
            raise ConfigError("campaign.max_runs", f"must be an integer >= 1, got {_short(mr)}")
        limit = DEFAULT_MAX_RUNS if mr is None else mr
        n = len(self)
        if n > limit:
            groups = self._groups()
            prod = f" ({' x '.join(str(len(m[0])) for _, m in groups)})" if len(groups) > 1 else ""
            raise ConfigError("campaign.max_runs", f"the campaign has {n:,} runs{prod}, more than the limit "
                              f"{limit:,}; set [campaign] max_runs = {n} (or --max-runs {n}) to run it anyway")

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
        """Every run's overrides ``{dotted key: value}`` (fixed first, then the axes), in order, as a list."""
        return list(self.iter_tasks())

    def iter_tasks(self):
        """:meth:`tasks` one at a time: the axes are expanded lazily (an odometer over the groups,
        the first varying slowest), nothing is listed in advance."""
        groups = [members for _, members in self._groups()]
        lens = [len(m[0]) for m in groups]
        if any(n == 0 for n in lens):
            return
        idx = [0] * len(groups)
        while True:
            ov = dict(self.fixed)
            for members, i in zip(groups, idx):
                for a in members:
                    ov[a.key] = a.value(i)
            yield ov
            j = len(idx) - 1
            while j >= 0:
                idx[j] += 1
                if idx[j] < lens[j]:
                    break
                idx[j] = 0
                j -= 1
            if j < 0:
                return

    # TOML/dict form ---------------------------------------------------------------------
    def to_dict(self):
        """The campaign as the tables of a campaign file (what :meth:`to_toml` writes)."""
        c = {"name": self.name, "base": self.base}
        if self.description:
            c["description"] = self.description
        if self.max_runs is not None:
            c["max_runs"] = self.max_runs
        return {"campaign": c, "fixed": dict(self.fixed), "axis": [a.to_dict() for a in self.axes]}

    @classmethod
    def from_dict(cls, d, source_dir=None, max_runs=None):
        """From the dict of a campaign TOML file; a relative ``base`` path is taken from ``source_dir``;
        ``max_runs`` (if given) wins over the file's ``[campaign] max_runs``."""
        if not isinstance(d, dict):
            raise ConfigError("campaign", f"must be a table, got {_short(d)}")
        for f in d:
            if f not in ("campaign", "fixed", "axis"):
                raise ConfigError(_name(f), "unknown table; allowed: [campaign], [fixed], [[axis]]")
        c = d.get("campaign")
        if not isinstance(c, dict):
            raise ConfigError("campaign", "missing [campaign] table with base = <scenario name or file>")
        for f in c:
            if f not in ("name", "base", "description", "max_runs"):
                raise ConfigError(f"campaign.{_name(f)}", "unknown field; allowed: name, base, description, max_runs")
        if "base" not in c:
            raise ConfigError("campaign.base", "missing")
        base = c["base"]
        if isinstance(base, str) and _is_path(base) and source_dir is not None and not os.path.isabs(base):
            base = str(Path(source_dir) / base)
        axes = d.get("axis", [])
        if not isinstance(axes, list):
            raise ConfigError("axis", "must be an array of tables [[axis]]")
        desc = c.get("description", "")
        if not isinstance(desc, str):
            raise ConfigError("campaign.description", f"must be a string, got {_short(desc)}")
        return cls(base=base, axes=tuple(Axis.from_dict(a, f"axis[{i}]") for i, a in enumerate(axes)),
                   fixed=d.get("fixed", {}), name=c.get("name", "campaign"), description=desc,
                   max_runs=c.get("max_runs") if max_runs is None else max_runs)

    @classmethod
    def from_toml(cls, path, max_runs=None):
        """Read a campaign file (see ``docs/campaigns.md`` for the format).

        Raises ConfigError naming the file for a missing file, a directory, a file that is not
        UTF-8 text (binary, UTF-16, Latin-1) or not valid TOML."""
        from ..scenario import read_toml
        p = Path(path)
        return cls.from_dict(read_toml(p, "campaign"), source_dir=p.parent, max_runs=max_runs)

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
    raise TypeError(f"cannot write {_short(v)} as TOML")        # pragma: no cover (values are checked)


