"""Registries: one owner for each choice a scenario can name.

Every choice list a user meets (``vessel.preset``, ``quay.model``, ``unberthing.method``,
``control.controller``) is the key list of one :class:`Registry`. The built-in entries are
registered by the modules that define them (:mod:`docking.presets`, :mod:`docking.contact`,
:mod:`docking.unberthing`, :mod:`docking.closed_loop`); the entries are strategy objects:

=====================  ==========================================  ================================
registry               entry                                       built-ins
=====================  ==========================================  ================================
``VESSELS``            :class:`docking.presets.VesselPreset`       cs3, cybership2, psv
``CONTACT_MODELS``     :class:`docking.contact.ContactModel`       step, rigid, fender, hull
``UNBERTHING_METHODS`` :class:`docking.unberthing.UnberthingMethod` UNB1, UNB2
``CONTROLLERS``        :class:`docking.platform.Controller`        thesis
=====================  ==========================================  ================================

A user adds an entry with one call::

    import docking
    docking.register_vessel(docking.VesselPreset(name="my_tug", params=my_tug_params, scale=1.0))
    docking.register_controller("mine", my_factory, modes=("transit", "hold"), mode_state="mode")
    docking.registry.CONTACT_MODELS.register("my_fender", MyFender())

or, from an installed package, through the entry-point group named by the registry (for
controllers ``docking.controllers``): each entry point ``name = "pkg.module:obj"`` is loaded on
first use and registered under ``name``.

The scenario schema, the CLI's help and the generated ``docs/scenario-keys.md`` read their choice
lists from here, so a new entry is one file plus one registration.

Besides a registered name, every registry accepts a reference ``"package.module:attribute"``: the
module is imported on use and the attribute is the entry. Worker processes of a campaign or an
envelope are spawned and do not see entries registered in the parent process; a reference
reaches them.
"""

from __future__ import annotations

import importlib
import sys
from importlib import metadata

from .errors import ConfigError

__all__ = ["Registry", "VESSELS", "CONTACT_MODELS", "UNBERTHING_METHODS", "CONTROLLERS", "is_reference"]


def is_reference(name):
    """Whether ``name`` has the form ``"package.module:attribute"`` (an entry imported on use)."""
    if not isinstance(name, str) or name.count(":") != 1:
        return False
    mod, attr = name.split(":")
    return bool(mod) and bool(attr) and all(p.isidentifier() for p in mod.split(".") + attr.split("."))


def import_reference(name, key="entry"):
    """The object a ``"package.module:attribute"`` reference names; ConfigError naming ``key`` if not."""
    mod, attr = name.split(":")
    try:
        obj = importlib.import_module(mod)
    except ImportError as exc:
        raise ConfigError(key, f"cannot import module {mod!r} of {name!r}: {exc}") from None
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ConfigError(key, f"module {mod!r} has no attribute {attr!r}") from None
    return obj


def _article(noun):
    return "an" if noun[:1].lower() in "aeiou" else "a"


def _same(a, b):
    """Whether two entries are one registration (the same object, or equal: a frozen dataclass
    made again from the same parts, e.g. a notebook cell that registers a Controller twice)."""
    if a is b:
        return True
    try:
        return bool(a == b)
    except Exception:                   # an entry whose == is not a truth value (arrays, ...)
        return False


class Registry:
    """A named set of strategy objects of one kind.

    Parameters
    ----------
    kind : str
        What the entries are, for messages (``"vessel preset"``).
    key : str
        The scenario key that names an entry (``"vessel.preset"``), for messages.
    builtins : tuple of str
        Modules whose import registers the built-in entries; imported on first use, so that
        importing the registry never imports the models.
    entry_point_group : str or None
        Entry-point group scanned on first use for entries of installed packages.
    """

    def __init__(self, kind, key, builtins=(), entry_point_group=None, entry_type=None):
        self.kind = kind
        self.key = key
        self._entry_type = entry_type        # "module:Class" an imported reference must be an instance of
        self._builtins = tuple(builtins)
        self._group = entry_point_group
        self._entries = {}
        self._loaded = False
        self._loading = False
        self._portable = set()         # names a fresh process registers too (built-ins, entry points)

    def _load(self):
        if self._loaded or self._loading:
            return
        self._loading = True
        try:
            for mod in self._builtins:
                importlib.import_module(mod)
            if self._group:
                for ep in metadata.entry_points(group=self._group):
                    if ep.name not in self._entries:
                        self._entries[ep.name] = ep.load()
                        self._portable.add(ep.name)    # installed: every worker's scan finds it too
            self._loaded = True
        finally:
            self._loading = False

    def register(self, name, entry, *, replace=False):
        """Add ``entry`` under ``name``; ``replace=True`` overwrites an existing one.

        Returns ``entry``, so the call can decorate a class or a factory.
        """
        if not isinstance(name, str) or not name or not name.replace("_", "").replace("-", "").isalnum():
            raise ValueError(f"{self.kind} name must be a non-empty word of letters, digits, '_' "
                             f"or '-', got {name!r}")
        builtin = self._loading or self._from_builtin_module()
        if not builtin:
            # the user's entry: the built-ins first, so that a name of theirs is a conflict now (or,
            # with replace=True, replaced now), not when they load later, inside some import
            self._load()
        if name in self._entries and not replace and not _same(self._entries[name], entry):
            raise ValueError(f"{self.kind} {name!r} is registered already; pass replace=True to "
                             f"overwrite it")
        self._entries[name] = entry
        if builtin:
            self._portable.add(name)               # a fresh process (a campaign worker) has it too
        else:
            self._portable.discard(name)
        return entry

    def _from_builtin_module(self):
        """Whether the registering call runs in the module-level code of one of the built-in
        modules (their import registers them in every process)."""
        f = sys._getframe(2)
        while f is not None:
            if f.f_code.co_name == "<module>" and f.f_globals.get("__name__") in self._builtins:
                return True
            f = f.f_back
        return False

    def is_local(self, name):
        """Whether ``name`` was registered by this process's own code (a script, a notebook): a
        spawned worker process, which imports only the built-ins and entry points, does not know
        it (name the entry by a ``"module:attribute"`` reference there)."""
        self._load()
        return isinstance(name, str) and name in self._entries and name not in self._portable

    def unregister(self, name):
        """Remove ``name`` (for tests and notebooks that register temporary entries)."""
        self._entries.pop(name, None)

    def get(self, name):
        """The entry named ``name`` (or a ``"module:attribute"`` reference, imported);
        :class:`~docking.errors.ConfigError` naming the key if unknown."""
        self._load()
        try:
            return self._entries[name]
        except (KeyError, TypeError):
            if is_reference(name):
                obj = import_reference(name, self.key)
                if self._entry_type is not None:
                    cls = import_reference(self._entry_type)
                    if not isinstance(obj, cls):
                        what = f"the class {obj.__name__}" if isinstance(obj, type) else f"a {type(obj).__name__}"
                        raise ConfigError(self.key, f"{name!r} is {what}, not {_article(self.kind)} {self.kind} (an instance of "
                                                    f"{cls.__module__}.{cls.__name__})")
                return obj
            raise ConfigError(self.key, f"must be one of {', '.join(self.names())} or a "
                                        f"'package.module:attribute' reference, got {name!r}") from None

    def check(self, key, name):
        """``name`` if it is a registered name or a reference (not imported); else ConfigError naming ``key``."""
        if isinstance(name, str) and (is_reference(name) or name in self):
            return name
        raise ConfigError(key, f"must be one of {', '.join(self.names())} or a "
                               f"'package.module:attribute' reference, got {name!r}")

    def names(self):
        """The registered names, in registration order (the built-ins first, unless an entry was
        registered before they loaded)."""
        self._load()
        return tuple(self._entries)

    def items(self):
        """``(name, entry)`` pairs in the order of :meth:`names`."""
        self._load()
        return tuple(self._entries.items())

    def __contains__(self, name):
        self._load()
        return name in self._entries

    def __iter__(self):
        return iter(self.names())

    def __len__(self):
        return len(self.names())

    def __repr__(self):
        return f"Registry({self.kind!r}, {list(self._entries)})"


#: Vessel presets: parameters, thrusters, windage, length scale and source together.
VESSELS = Registry("vessel preset", "vessel.preset", builtins=("docking.presets",),
                   entry_point_group="docking.vessels", entry_type="docking.presets:VesselPreset")
#: Quay contact models (the thesis's step force, rigid impact, fender, ...).
CONTACT_MODELS = Registry("contact model", "quay.model", builtins=("docking.contact.step", "docking.contact.rigid", "docking.contact.fender",
                                                                     "docking.contact.hull"),
                          entry_point_group="docking.contact_models", entry_type="docking.contact:ContactModel")
#: Unberthing methods of the thesis controller (UNB1, UNB2, ...).
UNBERTHING_METHODS = Registry("unberthing method", "unberthing.method",
                              builtins=("docking.unberthing",),
                              entry_point_group="docking.unberthing_methods",
                              entry_type="docking.unberthing:UnberthingMethod")
#: Controllers: :class:`docking.platform.Controller` around a factory ``(config, plant) -> HybridSubsystem``.
CONTROLLERS = Registry("controller", "control.controller", builtins=("docking.closed_loop", "docking.ferry"),
                       entry_point_group="docking.controllers")
