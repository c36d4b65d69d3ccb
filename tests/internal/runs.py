"""Shared, cached runs of shipped scenarios, so every test module pays for each case once."""

import functools

from docking.api import run


@functools.lru_cache(maxsize=None)
def case(name):
    return run(name)
