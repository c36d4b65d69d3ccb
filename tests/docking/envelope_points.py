"""The overrides of one envelope run, for tests: an operation's overrides merged one way."""

from docking.envelope.methods import parse_method
from docking.envelope.operations import operation_overrides


def point_overrides(base, method=None, point=None, operation="unberthing"):
    """The overrides of a run of scenario ``base`` for ``operation``: the operation's defaults, the
    keys of ``method`` (a label such as ``"UNB1:0.5"``, a parsed method, or None: the base's own),
    the operation's forced criteria, then ``point`` (a dict: wind and whatever else the test sets),
    in that order. As in the envelope (docking.envelope.search), the forced criteria win over the
    defaults and the method; the point comes last, so a test can set anything."""
    defaults, forced = operation_overrides(operation, base)
    if method is None:
        keys = {}
    else:
        keys = (parse_method(method) if isinstance(method, str) else method).overrides
    return {**defaults, **keys, **forced, **(point or {})}
