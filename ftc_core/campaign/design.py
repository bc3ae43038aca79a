"""The cases of a campaign: points in the space of :class:`~ftc_core.Scenario` parameters, times seeds.

A *design* numbers its cases ``0 .. len - 1`` and gives the varied values of
case ``i`` from ``i`` alone, so that a worker can rebuild any chunk of cases
from the design and two integers: nothing per case is ever materialised, and a
case does not depend on the chunk or the worker that runs it. Seeds vary
fastest: case ``i`` is point ``i // len(seeds)`` with seed ``seeds[i % len(seeds)]``.

* :class:`Factorial` -- every combination of the given values (the last name
  varies fastest);
* :class:`Sampled` -- ``n`` points drawn uniformly within ranges; point ``p``
  is drawn from its own stream ``(draw_seed, p)``, independent of the others.
"""
from __future__ import annotations

import math
import numbers
from abc import ABC, abstractmethod
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import param

from ..scenario import Bounded, BoundedInteger, ParameterTypeError, Scenario

NOT_VARIED = frozenset({"name", "seed"})
"""Parameters a design does not vary: the name, and the seed (given by ``seeds``)."""
MAX_CASES = 1_000_000
"""Default limit of a campaign's number of cases: the table takes about 100 bytes per case
(1e6 cases: about 0.1 GB, and about 1.5 h on two cores); pass ``max_cases=`` to go beyond."""


CASES_ADVICE = "ftc_core.campaign.MAX_CASES; Campaign(..., max_cases=...), --max-cases"
"""How the message of :func:`check_count` says to raise the limit (``ftc-campaign`` says ``--max-cases``)."""
SEED_ADVICE = "pass seeds=[...]"
"""How the message of :func:`check_names` says to vary the seed (``ftc-campaign`` says ``--seeds N``)."""
VARY_ADVICE = "give its values to Campaign(vary=...)"
"""How :meth:`Sampled.of` says to vary a parameter that is not real (``ftc-campaign`` says ``--vary``)."""


def check_count(n_cases: int, max_cases: int, what: str = "the campaign") -> None:
    """Raise ``ValueError`` naming ``max_cases`` if ``n_cases`` exceeds it."""
    if n_cases > max_cases:
        raise ValueError(f"{what} has {n_cases:,} cases, more than max_cases = {max_cases:,} ({CASES_ADVICE})")


def grid_values(name: str, values) -> tuple:
    """The values of ``name`` as a tuple of Python scalars, each of the parameter's type.

    A single value is a grid of one. ``ParameterTypeError`` (a ``ValueError``) names
    ``name`` for a value of another type (a string for a number, a sequence for a
    value); values out of range are kept: their cases are invalid.
    """
    if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
        values = (values,)
    out = tuple(v.item() if isinstance(v, np.generic) else v for v in values)
    if not out:
        raise ValueError(f"no values given for {name!r}")
    p = Scenario.param[name]
    for v in out:
        if isinstance(p, Bounded):
            p.check_type(v)                                    # the type only, not the range
        elif isinstance(p, param.Boolean) and not isinstance(v, bool):
            raise ParameterTypeError(f"{name} ({p.label}) values must be True or False, got "
                                     f"{type(v).__name__} {v!r}")
        elif not isinstance(v, (numbers.Number, str)):
            raise ParameterTypeError(f"{name} ({p.label}) values must be single values, got "
                                     f"{type(v).__name__} {v!r:.80}")
    return out


def check_names(names: Sequence[str]) -> None:
    """Raise ``ValueError`` unless every name is a variable parameter of :class:`Scenario`."""
    for name in names:
        if name == "seed":
            raise ValueError(f"the noise seed is not varied by name: {SEED_ADVICE}")
        if name not in Scenario.param or name in NOT_VARIED:
            raise ValueError(f"{name!r} is not a parameter of Scenario")


def check_seeds(seeds: Sequence[int], max_cases: int = MAX_CASES) -> np.ndarray:
    """The seeds as an int64 array; ``ValueError`` if empty, not integers or more than ``max_cases``."""
    if hasattr(seeds, "__len__"):                      # before a range is materialised
        check_count(len(seeds), max_cases, f"seeds={seeds!r:.40}")
    out = np.asarray(seeds)
    if out.ndim != 1 or out.size == 0 or not np.issubdtype(out.dtype, np.integer):
        raise ValueError(f"seeds must be a non-empty sequence of integers, got {seeds!r}")
    return out.astype(np.int64)


class Design(ABC):
    """Cases numbered ``0 .. len - 1``: :attr:`n_points` points times ``seeds`` (seeds vary fastest).

    Subclasses are frozen dataclasses with at least ``names`` (the varied
    :class:`Scenario` parameters, a tuple of str) and ``seeds`` (an int64 array).
    """

    names: tuple[str, ...]
    seeds: np.ndarray

    @property
    @abstractmethod
    def n_points(self) -> int:
        """Number of points in the parameter space."""

    @abstractmethod
    def point(self, p: int) -> tuple:
        """The varied values of point ``p``, in the order of :attr:`names`."""

    @abstractmethod
    def dtypes(self) -> dict[str, np.dtype]:
        """The dtype of each varied value, as its table column holds it."""

    def __len__(self) -> int:
        return self.n_points * len(self.seeds)

    def case(self, i: int) -> dict:
        """Varied values and ``seed`` of case ``i``."""
        if not 0 <= i < len(self):
            raise IndexError(f"case {i} is not in 0 .. {len(self) - 1}")
        p, k = divmod(i, len(self.seeds))
        return {**dict(zip(self.names, self.point(p))), "seed": int(self.seeds[k])}


@dataclass(frozen=True, eq=False)
class Factorial(Design):
    """Every combination of ``grids`` (one sequence of values per name; the last varies fastest).

    Attributes
    ----------
    names : tuple of str
    seeds : (s,) int64 array
    grids : tuple of tuple
        The values of each name, as Python scalars (numbers, strings or booleans).
    """

    names: tuple[str, ...]
    seeds: np.ndarray
    grids: tuple[tuple, ...]

    @classmethod
    def of(cls, vary: Mapping[str, Sequence], seeds: Sequence[int], max_cases: int = MAX_CASES) -> "Factorial":
        """The full factorial of ``vary`` (name -> values, :func:`grid_values`) times ``seeds``;
        ``ValueError`` beyond ``max_cases`` cases."""
        names = tuple(vary)
        check_names(names)
        seeds = check_seeds(seeds, max_cases)
        grids = tuple(grid_values(name, values) for name, values in vary.items())
        check_count(math.prod(len(g) for g in grids) * len(seeds), max_cases)
        return cls(names, seeds, grids)

    @property
    def n_points(self) -> int:
        return math.prod(len(g) for g in self.grids)

    def point(self, p: int) -> tuple:
        index = np.unravel_index(p, [len(g) for g in self.grids]) if self.grids else ()
        return tuple(g[int(j)] for g, j in zip(self.grids, index))

    def dtypes(self) -> dict[str, np.dtype]:
        return {name: np.asarray(g).dtype for name, g in zip(self.names, self.grids)}


@dataclass(frozen=True, eq=False)
class Sampled(Design):
    """``n`` points drawn uniformly in ``ranges`` (a ``(low, high)`` per real-valued name).

    Attributes
    ----------
    names : tuple of str
    seeds : (s,) int64 array
    low, high : (k,) float arrays
        The range of each name.
    n : int
        Number of points.
    draw_seed : int
        Seed of the draws (point ``p`` uses the stream ``(draw_seed, p)``).
    """

    names: tuple[str, ...]
    seeds: np.ndarray
    low: np.ndarray
    high: np.ndarray
    n: int
    draw_seed: int

    @classmethod
    def of(cls, ranges: Mapping[str, tuple[float, float]], n: int, seeds: Sequence[int],
           draw_seed: int = 0, max_cases: int = MAX_CASES) -> "Sampled":
        """``n`` uniform draws within ``ranges`` (name -> ``(low, high)``) times ``seeds``;
        ``ValueError`` beyond ``max_cases`` cases."""
        names = tuple(ranges)
        check_names(names)
        for name in names:
            p = Scenario.param[name]
            if not isinstance(p, Bounded) or isinstance(p, BoundedInteger):
                raise ValueError(f"{name!r} is not real-valued: {VARY_ADVICE}")
        bounds = np.array([ranges[k] for k in names], dtype=float).reshape(len(names), 2)
        if not np.all(np.isfinite(bounds)) or np.any(bounds[:, 0] > bounds[:, 1]):
            raise ValueError(f"ranges must be finite (low, high) with low <= high, got {dict(ranges)!r}")
        if isinstance(n, bool) or not isinstance(n, numbers.Real) or int(n) != n or n < 1:
            raise ValueError(f"n must be a positive integer, got {n!r}")
        seeds = check_seeds(seeds, max_cases)
        check_count(int(n) * len(seeds), max_cases)
        return cls(names, seeds, bounds[:, 0], bounds[:, 1], int(n), int(draw_seed))

    @property
    def n_points(self) -> int:
        return self.n

    def point(self, p: int) -> tuple:
        u = np.random.default_rng([self.draw_seed, p]).random(len(self.names))
        return tuple((self.low + (self.high - self.low) * u).tolist())

    def dtypes(self) -> dict[str, np.dtype]:
        return {name: np.dtype(float) for name in self.names}
