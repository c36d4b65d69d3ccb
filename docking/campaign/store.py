"""The campaign database (SQLite): schema, the writer, claims, and reading results back."""

from __future__ import annotations

import json
import math
import os
import re
import socket
import sqlite3
import time
import uuid
from pathlib import Path

from ..errors import ConfigError

#: Version of the database layout written by this module (table ``meta``).
SCHEMA_VERSION = 1

_STATUSES = ("ok", "failed", "error")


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



# ------------------------------------------------------------------------------------------
# the database
# ------------------------------------------------------------------------------------------
_BASE_COLUMNS = ("seq", "key", "campaign", "base", "params", "status", "success", "termination",
                 "failure", "failed_criterion", "jumps", "metrics", "result", "wall_time_s", "error_type", "error",
                 "traceback", "run_fn", "worker", "started_at", "finished_at")

#: columns added after the first schema: a database without them gets them when opened to write
#: (NULL in its older rows), and reads give None for them
_ADDED_COLUMNS = ("failed_criterion",)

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
    failure     TEXT,                               -- why it failed, in words (criterion or numerics)
    failed_criterion TEXT,                          -- the judged criterion that failed (a name)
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
CREATE TABLE IF NOT EXISTS claims (
    key         TEXT PRIMARY KEY,                   -- a run some writer is computing now
    owner       TEXT NOT NULL,                      -- that writer's random id
    host        TEXT,
    pid         INTEGER,
    claimed_at  REAL                                -- Unix time
);
"""

_SCHEMA_STATEMENTS = [st.strip() for st in re.sub(r"--[^\n]*", "", _SCHEMA).split(";") if st.strip()]

#: The row of table ``meta`` that marks a SQLite file as a campaign database: a file without it
#: (and without the tables of an older campaign database) is never written to.
FORMAT_MARKER = ("format", "docking.campaign")
_SQLITE_MAGIC = b"SQLite format 3\x00"
#: A claim by a writer on another host is taken over after this long (s); on this host a claim
#: is taken over as soon as its process is gone.
CLAIM_TTL_S = 3600.0


def _db_path(db):
    """``db`` as a Path, or ConfigError naming ``db`` if it is no file name (a str or a path)."""
    if not isinstance(db, (str, os.PathLike)):
        raise ConfigError("db", f"must be a file name (a str or a path), got {type(db).__name__} {db!r:.40}")
    return Path(db)


def check_db_path(db):
    """Refuse (ConfigError naming ``db``) a target that is not, and cannot become, a campaign database:
    a directory, a missing folder, a file that is not SQLite (a 1-byte text file included: it is
    never overwritten). An empty file or a new name is fine."""
    p = _db_path(db)
    if str(db) == "" or p.name == "":
        raise ConfigError("db", f"must be a file name, got {str(db)!r}")
    if p.is_dir():
        raise ConfigError("db", f"{p} is a directory; give a file name for the campaign database")
    parent = p.parent
    if not parent.is_dir():
        raise ConfigError("db", f"folder {parent} of {p} does not exist" if not parent.exists()
                          else f"{parent} is not a folder")
    if p.exists():
        if not p.is_file():
            raise ConfigError("db", f"{p} is not a regular file")
        try:
            with open(p, "rb") as f:
                head = f.read(len(_SQLITE_MAGIC))
        except OSError as exc:
            raise ConfigError("db", f"{p} cannot be read: {exc.strerror or exc}") from None
        if head and head != _SQLITE_MAGIC:
            raise ConfigError("db", f"{p} exists and is not a SQLite database: not overwriting it; "
                                    "give a new file name or a campaign database")
    return p


def _open(path, timeout):
    try:
        con = sqlite3.connect(str(path), timeout=timeout, isolation_level=None)   # explicit transactions
        con.execute(f"PRAGMA busy_timeout = {int(timeout * 1000)}")
    except sqlite3.Error as exc:
        raise ConfigError("db", f"{path} cannot be opened as a database: {exc}") from None
    return con


def _retry_locked(fn, timeout):
    """``fn()``, again while SQLite says the file is locked: switching to WAL takes an exclusive
    lock and may fail at once (no busy handler) while another writer is creating the tables."""
    deadline = time.monotonic() + timeout
    delay = 0.005
    while True:
        try:
            return fn()
        except sqlite3.OperationalError as exc:
            if "locked" not in str(exc) and "busy" not in str(exc) or time.monotonic() > deadline:
                raise
            time.sleep(delay)
            delay = min(0.2, 2 * delay)


def _tables(con):
    return {r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}


def _connect(db, create=True, timeout=60.0):
    """A connection to a campaign database; ``create``: make it (or its missing tables) if needed.

    The tables are created inside one ``BEGIN IMMEDIATE`` transaction, so writers starting
    together on a new file do it once; a file that is SQLite but not a campaign database (no
    ``meta`` marker, other tables) is refused, never altered."""
    path = _db_path(db)
    if not create:
        if not path.exists():
            raise FileNotFoundError(f"no campaign database at {path}")
        check_db_path(path)
    else:
        check_db_path(path)
    con = _open(path, timeout)
    try:
        if create:
            con.execute("BEGIN")                          # look before changing anything in the file
            try:
                _check_ours(con, path, create)
            finally:
                con.execute("COMMIT")
            _retry_locked(lambda: con.execute("PRAGMA journal_mode = WAL").fetchone(), timeout)
            # WAL + NORMAL: a committed row survives the process being killed; an OS crash may
            # lose the last commits (they are re-run on resume), never corrupts the file.
            con.execute("PRAGMA synchronous = NORMAL")
        con.execute("BEGIN IMMEDIATE" if create else "BEGIN")
        try:
            _check_ours(con, path, create)
            if create:
                for stmt in _SCHEMA_STATEMENTS:
                    con.execute(stmt)
                have = {r[1] for r in con.execute("PRAGMA table_info(runs)")}
                for c in _ADDED_COLUMNS:            # a database made before the column was
                    if c not in have:
                        con.execute(f"ALTER TABLE runs ADD COLUMN {c} TEXT")
                row = con.execute("SELECT value FROM meta WHERE name = 'schema_version'").fetchone()
                if row is None:
                    con.execute("INSERT INTO meta VALUES ('schema_version', ?)", (str(SCHEMA_VERSION),))
                elif str(row[0]) != str(SCHEMA_VERSION):
                    raise ConfigError("db", f"{path} has campaign schema version {row[0]}, this code writes "
                                            f"{SCHEMA_VERSION}")
                con.execute("INSERT OR IGNORE INTO meta VALUES (?, ?)", FORMAT_MARKER)
            con.execute("COMMIT")
        except BaseException:
            con.execute("ROLLBACK")
            raise
    except sqlite3.DatabaseError as exc:
        con.close()
        raise ConfigError("db", f"{path} is not a usable campaign database: {exc}") from None
    except BaseException:
        con.close()
        raise
    return con


def _check_ours(con, path, create):
    """Raise ConfigError unless the open file is empty or a campaign database."""
    tables = _tables(con)
    if not tables:
        if not create:
            raise ConfigError("db", f"{path} is an empty database, no campaign results in it")
        return
    ours = False
    if "meta" in tables:
        rows = dict(con.execute("SELECT name, value FROM meta"))
        ours = rows.get(FORMAT_MARKER[0]) == FORMAT_MARKER[1] or (
            "schema_version" in rows and "runs" in tables)      # written before the marker existed
    if not ours:
        raise ConfigError("db", f"{path} is a SQLite database but not a campaign database (tables: "
                                f"{', '.join(sorted(tables)[:5])}): not writing to it; give another file")


def _metric_column(name):
    return f"metric_{name}" if re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", str(name)) else None


def _pid_alive(pid):
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError, TypeError):
        return True                                       # exists (another user), or cannot tell
    return True


class _Store:
    """One campaign process's writer: one committed transaction per finished run, and claims.

    Several writers may share a database (two campaigns started together, the same campaign
    started twice): before computing a point, a writer claims it (table ``claims``, in a
    ``BEGIN IMMEDIATE`` transaction); a point that is stored, or claimed by a live writer, is
    not computed again. A claim is released when its row is written or its writer closes; one
    whose process is gone (same host) or older than :data:`CLAIM_TTL_S` (other host) is taken over.
    """

    def __init__(self, db):
        self.con = _connect(db)
        self.columns = {r[1] for r in self.con.execute("PRAGMA table_info(runs)")}
        self.owner = uuid.uuid4().hex
        self.host = socket.gethostname()
        self.pid = os.getpid()

    def statuses(self):
        return dict(self.con.execute("SELECT key, status FROM runs"))

    def claim(self, keys, retry_errors=False):
        """Claim the points ``keys`` for this writer; returns ``(claimed, elsewhere)``: the keys to
        compute now, and those another live writer is computing. Keys stored meanwhile (by
        another writer) are in neither."""
        claimed, elsewhere = [], []
        now = time.time()
        self.con.execute("BEGIN IMMEDIATE")
        try:
            for k in keys:
                row = self.con.execute("SELECT status FROM runs WHERE key = ?", (k,)).fetchone()
                if row is not None and not (retry_errors and row[0] == "error"):
                    continue
                c = self.con.execute("SELECT owner, host, pid, claimed_at FROM claims WHERE key = ?",
                                     (k,)).fetchone()
                if c is not None and c[0] != self.owner and not self._stale(c, now):
                    elsewhere.append(k)
                    continue
                self.con.execute("INSERT INTO claims VALUES (?, ?, ?, ?, ?) ON CONFLICT(key) DO UPDATE SET "
                                 "owner = excluded.owner, host = excluded.host, pid = excluded.pid, "
                                 "claimed_at = excluded.claimed_at", (k, self.owner, self.host, self.pid, now))
                claimed.append(k)
            self.con.execute("COMMIT")
        except BaseException:
            self.con.execute("ROLLBACK")
            raise
        return claimed, elsewhere

    def _stale(self, claim, now):
        owner, host, pid, at = claim
        if host == self.host:
            return not _pid_alive(pid) if pid is not None else True
        return at is None or now - at > CLAIM_TTL_S

    def release(self):
        """Drop this writer's remaining claims (interrupted or finished)."""
        try:
            self.con.execute("DELETE FROM claims WHERE owner = ?", (self.owner,))
        except sqlite3.Error:                              # pragma: no cover - closing anyway
            pass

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
               "failed_criterion": _str_or_none(res.get("failed_criterion")),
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
            row[col] = None if v is None else float(v)
        cols = ", ".join(f'"{c}"' for c in row)
        marks = ", ".join("?" for _ in row)
        update = ", ".join(f'"{c}" = excluded."{c}"' for c in row if c != "key")
        self.con.execute("BEGIN IMMEDIATE")
        try:
            new = [c for c in row if c not in self.columns]
            if new:             # another writer may have added them: look again, inside the lock
                self.columns = {r[1] for r in self.con.execute("PRAGMA table_info(runs)")}
                for c in new:
                    if c not in self.columns:
                        self.con.execute(f'ALTER TABLE runs ADD COLUMN "{c}" REAL')
                        self.columns.add(c)
            self.con.execute(f"INSERT INTO runs ({cols}) VALUES ({marks}) "
                             f"ON CONFLICT(key) DO UPDATE SET {update}", list(row.values()))
            self.con.execute("DELETE FROM claims WHERE key = ?", (key,))
            self.con.execute("COMMIT")
        except BaseException:
            self.con.execute("ROLLBACK")
            raise

    def close(self):
        self.release()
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
        parameter becomes ``metric.<name>``) -- a table for :func:`to_pandas` or ``csv``;
        without the ``traceback`` and ``result`` columns (read them with ``flat=False``).
    full : bool
        Also the whole dict the run function returned (``result``: modes, config, ...).

    Each row has ``key, campaign, base, params, status, success (bool|None), termination,
    failure, failed_criterion, jumps, metrics, wall_time_s, error_type, error, traceback, run_fn, worker,
    started_at, finished_at``.
    """
    con = _connect(db, create=False)
    try:
        con.row_factory = sqlite3.Row
        have = {r[1] for r in con.execute("PRAGMA table_info(runs)")}
        cols = [c for c in _BASE_COLUMNS if c != "seq" and (full or c != "result") and c in have]
        sel = ", ".join(cols)
        where, args = [], []
        if status is not None:
            sts = [status] if isinstance(status, str) else list(status)
            bad = [x for x in sts if x not in ("ok", "failed", "error")]
            if bad:
                raise ConfigError("status", f"must be 'ok', 'failed' or 'error' (or a list of them), got {bad[0]!r}")
            where.append(f"status IN ({', '.join('?' for _ in sts)})")
            args += sts
        sql = f"SELECT {sel} FROM runs" + (f" WHERE {' AND '.join(where)}" if where else "") + " ORDER BY seq"
        rows = [dict(r) for r in con.execute(sql, args)]
    finally:
        con.close()
    for r in rows:
        for c in _ADDED_COLUMNS:                # read from a database made before the column was
            r.setdefault(c, None)
        r["params"] = json.loads(r["params"])
        r["metrics"] = json.loads(r["metrics"]) if r["metrics"] is not None else {}
        r["success"] = None if r["success"] is None else bool(r["success"])
        if full:
            r["result"] = json.loads(r["result"]) if r["result"] is not None else None
    if keys is not None:
        if isinstance(keys, (str, bytes)):
            raise ConfigError("keys", "must be a sequence of run keys (e.g. CampaignSummary.keys), got a string")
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
    """:func:`load_results` (``flat=True``) as a ``pandas.DataFrame``.

    Needs pandas, an optional dependency: ``pip install 'hybrid-docking[pandas]'``. Without it
    this raises ImportError saying so; :func:`load_results` gives the same table as dicts."""
    try:
        import pandas as pd
    except ImportError:
        raise ImportError("to_pandas needs pandas, which is not installed: pip install 'hybrid-docking[pandas]' "
                          "(the 'pandas' extra); load_results(db, flat=True) gives the same table as a list "
                          "of dicts") from None
    kwargs.setdefault("flat", True)
    return pd.DataFrame(load_results(db, **kwargs))
