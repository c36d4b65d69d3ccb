"""The one error type for bad parameters and scenarios.

Every model validates its parameters once, when they are built, and raises
:class:`ConfigError` with a message that names the field and what is allowed,
e.g. ``vessel.mass: must be > 0 kg, got -1``. The CLI turns it into one line
and exit code 2.
"""


class ConfigError(ValueError):
    """A parameter or scenario value is missing, of the wrong kind, or out of range."""

    def __init__(self, field, problem):
        self.field = field
        self.problem = problem
        super().__init__(f"{field}: {problem}")


def check_positive(field, value, unit=""):
    """Return ``float(value)`` if it is finite and > 0, else raise ConfigError."""
    v = _as_float(field, value)
    if not v > 0:
        raise ConfigError(field, f"must be > 0{' ' + unit if unit else ''}, got {value!r}")
    return v


def check_nonnegative(field, value, unit=""):
    """Return ``float(value)`` if it is finite and >= 0, else raise ConfigError."""
    v = _as_float(field, value)
    if not v >= 0:
        raise ConfigError(field, f"must be >= 0{' ' + unit if unit else ''}, got {value!r}")
    return v


def check_range(field, value, lo, hi, unit=""):
    """Return ``float(value)`` if lo <= value <= hi, else raise ConfigError."""
    v = _as_float(field, value)
    if not lo <= v <= hi:
        raise ConfigError(field, f"must be in [{lo}, {hi}]{' ' + unit if unit else ''}, got {value!r}")
    return v


def check_choice(field, value, choices):
    """Return ``value`` if it is one of ``choices``, else raise ConfigError."""
    if value not in choices:
        allowed = ", ".join(repr(c) for c in choices)
        raise ConfigError(field, f"must be one of {allowed}, got {value!r}")
    return value


def check_finite(field, value, unit=""):
    """Return ``float(value)`` if it is a finite number (not a bool), else raise ConfigError."""
    return _as_float(field, value)


def check_triple(field, value, check, dofs="surge, sway, yaw", **kw):
    """Broadcast a scalar to three DOFs and check each entry with ``check(field[i], v, **kw)``."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        value = (value, value, value)
    try:
        items = tuple(value)
    except TypeError:
        raise ConfigError(field, f"must be a number or 3 numbers ({dofs}), got {value!r}") from None
    if len(items) != 3:
        raise ConfigError(field, f"must have 3 entries ({dofs}), got {len(items)}")
    return tuple(check(f"{field}[{i}]", v, **kw) for i, v in enumerate(items))


def check_matrix3(field, value, unit=""):
    """Return ``value`` as a read-only finite 3x3 float array, else raise ConfigError."""
    import numpy as np

    u = f" [{unit}]" if unit else ""
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(field, f"must be a 3x3 matrix of numbers{u}, got {value!r}") from None
    if a.shape != (3, 3):
        raise ConfigError(field, f"must be a 3x3 matrix{u}, got shape {a.shape}")
    bad = np.argwhere(~np.isfinite(a))
    if bad.size:
        i, j = bad[0]
        raise ConfigError(f"{field}[{i}][{j}]", f"must be finite, got {a[i, j]!r}")
    a.setflags(write=False)
    return a


def _as_float(field, value):
    if isinstance(value, bool):
        raise ConfigError(field, f"must be a number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(field, f"must be a number, got {value!r}") from None
    if v != v or v in (float("inf"), float("-inf")):
        raise ConfigError(field, f"must be finite, got {value!r}")
    return v
