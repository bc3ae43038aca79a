"""One computation for every page that asks for the same thing: a bounded, single-flight LRU cache.

Thirty pages following a lecturer ask for the same scenario at the same moment; the runs are
bit-deterministic, so one computation serves them all, exactly. :class:`SharedResults` keeps
the latest results by key, within a number of entries and of bytes (:func:`array_bytes`), and
computes a key asked for by several threads at once in the first of them only, the others
waiting for its result (or its exception: nothing is kept then). The values it keeps are shared
between pages, so their arrays are made read-only: a view that wrote into one would change
another student's page (:func:`freeze_arrays`).

What the views derive from a shared result (decimated series, contour lines, labels) is the same on
every page that shows it: :class:`Derived` computes it once per result's part (its run, its region
map) and name, and keeps the latest ones (:data:`DERIVED`, for the pages of this process).
"""
from __future__ import annotations

import dataclasses
import threading
import weakref
from collections import OrderedDict
from collections.abc import Callable, Hashable
from concurrent.futures import Future
from typing import Generic, TypeVar

import numpy as np

T = TypeVar("T")
DEPTH = 4        # a result's arrays are at most this many dataclasses deep (Result.sim.unadapted.x)


def _arrays(value: object, depth: int = DEPTH):
    """The numpy arrays among ``value``'s dataclass fields, recursively (``depth`` levels)."""
    if isinstance(value, np.ndarray):
        yield value
    elif dataclasses.is_dataclass(value) and not isinstance(value, type) and depth > 0:
        for field in dataclasses.fields(value):
            yield from _arrays(getattr(value, field.name), depth - 1)


def array_bytes(value: object) -> int:
    """The bytes held by the arrays of ``value`` (each memory block once, views counted at their base)."""
    blocks = {}
    for a in _arrays(value):
        while isinstance(a.base, np.ndarray):
            a = a.base
        blocks[id(a)] = a.nbytes
    return sum(blocks.values())


def freeze_arrays(value: T) -> T:
    """``value`` with its arrays made read-only (in place); returns it."""
    for a in _arrays(value):
        a.setflags(write=False)
    return value


class SharedResults(Generic[T]):
    """The latest values by key, computed once each, within ``max_entries`` and ``max_bytes``.

    Parameters
    ----------
    max_entries : int
        The most values kept (at least 1).
    max_bytes : int
        The most bytes their arrays hold together (:func:`array_bytes`); a value larger than this
        alone is handed to its callers but not kept.
    """

    def __init__(self, max_entries: int, max_bytes: int):
        if max_entries < 1 or max_bytes < 0:
            raise ValueError(f"max_entries must be at least 1 and max_bytes at least 0, "
                             f"not {max_entries} and {max_bytes}")
        self.max_entries, self.max_bytes = max_entries, max_bytes
        self._lock = threading.Lock()
        self._kept: OrderedDict[Hashable, tuple[T, int]] = OrderedDict()
        self._bytes = 0
        self._flights: dict[Hashable, Future] = {}
        self.computed = 0        # computations made (a hit or a wait for another's computes nothing)

    def get(self, key: Hashable, compute: Callable[[], T]) -> T:
        """The value of ``key``: kept, being computed by another thread (waited for), or ``compute()``."""
        with self._lock:
            if key in self._kept:
                self._kept.move_to_end(key)
                return self._kept[key][0]
            flight = self._flights.get(key)
            mine = flight is None
            if mine:
                flight = self._flights[key] = Future()
                self.computed += 1
        if not mine:
            return flight.result()
        try:
            value = freeze_arrays(compute())
        except BaseException as exc:
            with self._lock:
                del self._flights[key]
            flight.set_exception(exc)
            raise
        with self._lock:
            del self._flights[key]
            self._keep(key, value)
        flight.set_result(value)
        return value

    def holds(self, key: Hashable) -> bool:
        """Whether the value of ``key`` is kept (:meth:`get` would hand it over without computing)."""
        with self._lock:
            return key in self._kept

    def _keep(self, key: Hashable, value: T) -> None:
        size = array_bytes(value)
        if size > self.max_bytes:
            return
        self._kept[key] = (value, size)
        self._bytes += size
        while len(self._kept) > self.max_entries or self._bytes > self.max_bytes:
            _, (_, dropped) = self._kept.popitem(last=False)
            self._bytes -= dropped

    def sizes(self) -> tuple[int, int]:
        """The number of values kept and the bytes their arrays hold."""
        with self._lock:
            return len(self._kept), self._bytes

    def clear(self) -> None:
        """Forget every value kept (computations under way still finish and are handed out)."""
        with self._lock:
            self._kept.clear()
            self._bytes = 0


class Derived:
    """Values derived from shared objects, computed once per object and name, the latest
    ``max_entries`` kept.

    The objects are those :class:`SharedResults` hands out (a result's run, its region map): pages
    that show the same one get the same derived value, its arrays made read-only (in its dicts and
    lists too). An entry refers to its object weakly (it keeps no run alive) and is used only while
    that object lives: an ``id`` reused by a new object is not taken for the old one's.

    Parameters
    ----------
    max_entries : int
        The most values kept (at least 1).
    """

    def __init__(self, max_entries: int):
        if max_entries < 1:
            raise ValueError(f"max_entries must be at least 1, not {max_entries}")
        self.max_entries = max_entries
        self._lock = threading.Lock()
        self._kept: OrderedDict[tuple[int, Hashable], tuple[weakref.ref, object]] = OrderedDict()
        self.computed = 0

    def get(self, owner: object, name: Hashable, compute: Callable[[], T]) -> T:
        """The value ``name`` of ``owner``: kept, or ``compute()`` (then kept)."""
        key = (id(owner), name)
        with self._lock:
            kept = self._kept.get(key)
            if kept is not None and kept[0]() is owner:
                self._kept.move_to_end(key)
                return kept[1]
        value = compute()
        for a in _nested_arrays(value):
            a.setflags(write=False)
        with self._lock:
            self.computed += 1
            self._kept[key] = (weakref.ref(owner), value)
            self._kept.move_to_end(key)
            while len(self._kept) > self.max_entries:
                self._kept.popitem(last=False)
        return value

    def __len__(self) -> int:
        with self._lock:
            return len(self._kept)


def _nested_arrays(value: object):
    """The numpy arrays in ``value``: itself, or in its dicts, lists and tuples (recursively)."""
    if isinstance(value, np.ndarray):
        yield value
    elif isinstance(value, dict):
        for v in value.values():
            yield from _nested_arrays(v)
    elif isinstance(value, (list, tuple)):
        for v in value:
            yield from _nested_arrays(v)


DERIVED_ENTRIES = 64      # a few views' values for each of the latest results (the pages' own few)
DERIVED = Derived(DERIVED_ENTRIES)
