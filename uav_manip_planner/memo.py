"""A bounded memo: a dict of at most ``size`` entries; the oldest goes first when it is full."""
from __future__ import annotations


class Memo:
    """Results kept by key (values may be None: a memoised "no solution")."""

    def __init__(self, size: int):
        self.size = size
        self._d: dict = {}

    def __contains__(self, key) -> bool:
        return key in self._d

    def get(self, key):
        return self._d.get(key)

    def put(self, key, value) -> None:
        if len(self._d) >= self.size:
            del self._d[next(iter(self._d))]
        self._d[key] = value
