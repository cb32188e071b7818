"""Caches of set-up results (deformation bases, accessory followers) that per-frame work reuses.

Keyed by data, never by name: a fingerprint of the mesh (topology and rest positions) plus what was fitted
to it, so a renamed or swapped mesh can never be served another mesh's basis. Bounded (least recently used
goes first) and cleared on file load and unregister, so memory does not grow over a long session.
"""

from __future__ import annotations

from collections import OrderedDict

import bpy

_CACHES: list["DataCache"] = []


class DataCache:
    """A small least-recently-used map; ``max_entries`` bounds it (a basis of a 17k-vertex face is ~7 MB)."""

    def __init__(self, name: str, max_entries: int = 8):
        self.name = name
        self.max_entries = max_entries
        self._items: OrderedDict = OrderedDict()
        _CACHES.append(self)

    def __contains__(self, key) -> bool:
        return key in self._items

    def __len__(self) -> int:
        return len(self._items)

    def get(self, key, default=None):
        if key not in self._items:
            return default
        self._items.move_to_end(key)
        return self._items[key]

    def put(self, key, value):
        """Store ``value`` (dropping the least recently used entries beyond the bound); returns it."""
        self._items[key] = value
        self._items.move_to_end(key)
        while len(self._items) > self.max_entries:
            self._items.popitem(last=False)
        return value

    def setdefault(self, key, value):
        """Keep an existing entry (a worker may race the main thread to the same fit)."""
        return self.get(key) if key in self._items else self.put(key, value)

    def clear(self) -> None:
        self._items.clear()


def clear_all() -> None:
    """Empty every cache (file load, unregister)."""
    for cache in _CACHES:
        cache.clear()


@bpy.app.handlers.persistent
def _on_load_post(*_args) -> None:
    clear_all()


def register() -> None:
    if _on_load_post not in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.append(_on_load_post)


def unregister() -> None:
    if _on_load_post in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.remove(_on_load_post)
    clear_all()
