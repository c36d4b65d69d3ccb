"""The public API reference, ``docs/api.md``: every public name of ``hybrid`` and ``docking``.

``python -m docking.apidoc > docs/api.md`` writes it from the packages' ``__all__``, their
signatures and the first line of each docstring (for a constant, the ``#:`` comment above it
in the source). ``tests/test_api_docs.py`` checks that the page is current and that every name
on it says what it is.
"""

from __future__ import annotations

import importlib
import inspect
import re
import sys

__all__ = ["MODULES", "entries", "markdown"]

#: The modules whose ``__all__`` is the public API, in the order of the page.
MODULES = ("hybrid", "hybrid.sets", "hybrid.composite", "hybrid.symbolic", "hybrid.ensemble",
           "hybrid.solution", "hybrid.plotting", "docking", "docking.campaign", "docking.envelope",
           "docking.contact", "docking.registry", "docking.metrics", "docking.plots", "docking.errors")


def _first_line(doc):
    doc = inspect.cleandoc(doc or "")
    para = doc.split("\n\n", 1)[0]
    return " ".join(line.strip() for line in para.splitlines()).strip()


def _comment_of(module, name):
    """The ``#:`` comment lines right above ``name = ...`` in the module's source, joined."""
    try:
        lines = inspect.getsource(module).splitlines()
    except (OSError, TypeError):
        return ""
    pat = re.compile(rf"^{re.escape(name)}\s*(:[^=]*)?=")
    for i, line in enumerate(lines):
        if pat.match(line):
            out = []
            k = i - 1
            while k >= 0 and lines[k].lstrip().startswith("#:"):
                out.insert(0, lines[k].lstrip()[2:].strip())
                k -= 1
            return " ".join(out)
    return ""


def _signature(obj):
    try:
        return str(inspect.signature(obj))
    except (TypeError, ValueError):
        return "(...)"


def _own_doc(obj):
    """The first line of a class's or routine's own docstring ('' for a dataclass's generated one)."""
    doc = obj.__doc__
    if isinstance(obj, type) and doc and doc.startswith(f"{obj.__name__}("):
        return ""
    return _first_line(doc)


def _constant_doc(mod, name, obj):
    """The ``#:`` comment of a constant: in ``mod``, else in the module of either package that
    holds the same object under that name (a re-exported registry, preset, ...)."""
    homes = [mod] + [sys.modules[m] for m in sorted(sys.modules)
                     if m.split(".")[0] in ("hybrid", "docking") and sys.modules[m] is not mod
                     and getattr(sys.modules[m], name, None) is obj]
    for m in homes:
        doc = _comment_of(m, name)
        if doc:
            return doc
    return ""


def _members(cls):
    """Public methods and properties defined on ``cls`` itself: (name, kind, signature, doc)."""
    out = []
    for name, member in vars(cls).items():
        if name.startswith("_"):
            continue
        # inspect.getdoc: an override without a docstring of its own shows its base class's
        if isinstance(member, property):
            doc = member.__doc__ or next((inspect.getdoc(vars(k)[name]) for k in cls.__mro__[1:]
                                          if isinstance(vars(k).get(name), property)), None)
            out.append((name, "property", "", _first_line(doc)))
        elif isinstance(member, (classmethod, staticmethod)):
            fn = member.__func__
            out.append((name, type(member).__name__, _signature(fn), _first_line(inspect.getdoc(getattr(cls, name)))))
        elif inspect.isfunction(member):
            sig = _signature(member).replace("(self, ", "(").replace("(self)", "()")
            out.append((name, "method", sig, _first_line(inspect.getdoc(getattr(cls, name)))))
    return out


def entries():
    """Every public name: a list of dicts with ``module, name, kind, signature, doc, members``."""
    out, seen = [], {}
    for modname in MODULES:
        mod = importlib.import_module(modname)
        names = getattr(mod, "__all__", None)
        if names is None:
            names = [n for n, v in vars(mod).items() if not n.startswith("_") and
                     getattr(v, "__module__", None) == modname and (inspect.isclass(v) or inspect.isfunction(v))]
        for name in names:
            obj = getattr(mod, name)
            if (inspect.isclass(obj) or inspect.isroutine(obj)) and id(obj) in seen:
                out.append(dict(module=modname, name=name, kind="see", signature="",
                                doc=f"the same as `{seen[id(obj)]}`", members=[]))
                continue
            if inspect.isclass(obj) or inspect.isroutine(obj):
                seen[id(obj)] = f"{modname}.{name}"
            if inspect.isclass(obj):
                kind, sig, members = "class", _signature(obj), _members(obj)
            elif inspect.isroutine(obj):
                kind, sig, members = "function", _signature(obj), []
            elif inspect.ismodule(obj):
                kind, sig, members = "module", "", []
            else:
                kind, sig, members = "constant", "", []
            if kind == "constant":
                doc = _constant_doc(mod, name, obj)
            else:
                doc = _first_line(obj.__doc__) if kind == "module" else _own_doc(obj)
                doc = doc or _comment_of(mod, name)
            out.append(dict(module=modname, name=name, kind=kind, signature=sig, doc=doc, members=members))
    return out


def markdown():
    """``docs/api.md`` as a string."""
    lines = ["# Public API", "",
             "Every public name of `hybrid` and `docking` (each module's `__all__`), with its signature and",
             "what it is. Generated from the code: `python -m docking.apidoc > docs/api.md`",
             "(`tests/test_api_docs.py` keeps it current). The guides are the other pages of `docs/`.", ""]
    current = None
    for e in entries():
        if e["module"] != current:
            current = e["module"]
            mod = sys.modules[current]
            lines += [f"## `{current}`", "", _first_line(mod.__doc__) or "", ""]
        if e["kind"] in ("class", "function"):
            lines.append(f"- **`{e['name']}{e['signature']}`** ({e['kind']}): {e['doc']}")
        else:
            lines.append(f"- **`{e['name']}`** ({e['kind']}): {e['doc']}")
        for name, kind, sig, doc in e["members"]:
            lines.append(f"  - `{name}{sig}` ({kind}): {doc}")
    lines.append("")
    return "\n".join(lines)


if __name__ == "__main__":                                  # pragma: no cover
    sys.stdout.write(markdown())
