"""The rules that combine a scenario's parameters, as data: one table drives the checks
(:meth:`Scenario.validate <ftc_core.scenario.Scenario.validate>`), each parameter's range given
the others (:meth:`Scenario.allowed_range <ftc_core.scenario.Scenario.allowed_range>`, the
sliders' dynamic ranges) and which parameters those ranges depend on.

A rule reads the values as a mapping ``v`` (``v["Tf"]``); a caller with limits of its own
(the page's budget) adds rules to :data:`RULES`, e.g. with :func:`ratio_rule`.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import NamedTuple

MAX_SAMPLES = 2_000_000


def _short(x) -> str:
    """A number as short as it is exact: ``100`` for 100.0, ``0.1``, ``1e-05``, ``nan``."""
    text = repr(x)
    return text[:-2] if text.endswith(".0") else text


class Range(NamedTuple):
    """The values a rule leaves one parameter: ``lo .. hi``, each end inclusive or not."""

    lo: float = -math.inf
    hi: float = math.inf
    lo_inclusive: bool = True
    hi_inclusive: bool = True

    def __and__(self, other: "Range") -> "Range":
        """The intersection (at equal ends, an exclusive end wins)."""
        lo, lo_inc = max((self.lo, not self.lo_inclusive), (other.lo, not other.lo_inclusive))
        hi, hi_inc = min((self.hi, self.hi_inclusive), (other.hi, other.hi_inclusive))
        return Range(lo, hi, not lo_inc, hi_inc)


@dataclass(frozen=True, kw_only=True)
class Rule:
    """One combination rule of the parameters ``names``.

    Attributes
    ----------
    names : the parameters it involves, as its message names them
    holds : ``holds(v)``: whether the values ``v`` satisfy it
    message : ``message(v)``: what is wrong, for values that break it
    ranges : per parameter, ``ranges[name](v)``: the :class:`Range` it leaves ``name``
        given the other values of ``v``
    """

    names: tuple[str, ...]
    holds: Callable[[Mapping], bool]
    message: Callable[[Mapping], str]
    ranges: Mapping[str, Callable[[Mapping], Range]] = field(default_factory=dict)


def _margin_rule(i: int) -> Rule:
    eps, S = f"eps{i}", f"S{i}"
    return Rule(names=(eps, S), holds=lambda v: v[eps] < v[S],
                message=lambda v: f"{eps} must be in [0, {S}) = [0, {_short(v[S])}), got {eps} = {_short(v[eps])}",
                ranges={eps: lambda v: Range(hi=v[S], hi_inclusive=False),
                        S: lambda v: Range(lo=v[eps], lo_inclusive=False)})


def ratio_rule(num: str, den: str, limit: float, message: Callable[[Mapping], str], slack: float = 0.0) -> Rule:
    """The rule ``v[num] / v[den] <= limit`` (checked with a relative ``slack``), e.g. a budget of samples.

    It leaves ``num`` at most ``limit * v[den]`` and ``den`` at least ``v[num] / limit``.
    """
    return Rule(names=(num, den), holds=lambda v: v[num] / v[den] <= limit * (1 + slack), message=message,
                ranges={num: lambda v: Range(hi=limit * v[den]), den: lambda v: Range(lo=v[num] / limit)})


RULES: tuple[Rule, ...] = (
    _margin_rule(1),
    _margin_rule(2),
    Rule(names=("T_win", "Ts"), holds=lambda v: not v["T_win"] < 2 * v["Ts"] * (1 - 1e-9),
         message=lambda v: f"T_win must be >= 2*Ts = {_short(2 * v['Ts'])} s, got T_win = {_short(v['T_win'])} s",
         ranges={"T_win": lambda v: Range(lo=2 * v["Ts"]), "Ts": lambda v: Range(hi=v["T_win"] / 2)}),
    Rule(names=("t_start", "Tf", "T_end"), holds=lambda v: not v["t_start"] + v["Tf"] > v["T_end"],
         message=lambda v: f"t_start + Tf must be <= T_end = {_short(v['T_end'])} s, "
                           f"got t_start + Tf = {_short(v['t_start'] + v['Tf'])} s",
         ranges={"Tf": lambda v: Range(hi=v["T_end"] - v["t_start"]),
                 "T_end": lambda v: Range(lo=v["t_start"] + v["Tf"]),
                 "t_start": lambda v: Range(hi=v["T_end"] - v["Tf"])}),
    Rule(names=("Tf", "Tf_max"), holds=lambda v: not v["Tf"] > v["Tf_max"],
         message=lambda v: f"Tf must be <= Tf_max = {_short(v['Tf_max'])} s, got Tf = {_short(v['Tf'])} s",
         ranges={"Tf": lambda v: Range(hi=v["Tf_max"]), "Tf_max": lambda v: Range(lo=v["Tf"])}),
    ratio_rule("T_end", "Ts", MAX_SAMPLES,
               lambda v: f"T_end/Ts must be <= {MAX_SAMPLES} samples, got {v['T_end'] / v['Ts']:.0f} "
                         f"with T_end = {_short(v['T_end'])} s, Ts = {_short(v['Ts'])} s"),
)
"""The scenario's combination rules, in the order :meth:`Scenario.validate` checks them."""


def allowed_range(name: str, values: Mapping, rules: tuple[Rule, ...] = RULES) -> Range:
    """The range the ``rules`` leave parameter ``name`` given the other ``values`` (not its own bounds)."""
    out = Range()
    for rule in rules:
        if name in rule.ranges:
            out &= rule.ranges[name](values)
    return out


def range_dependencies(name: str | None = None, rules: tuple[Rule, ...] = RULES) -> tuple[str, ...]:
    """The other parameters the range of ``name`` depends on; without ``name``, every parameter some
    other parameter's range depends on (in the order of the table)."""
    out: dict[str, None] = {}
    for rule in rules:
        bounded = [m for m in rule.ranges if name is None or m == name]
        out.update((n, None) for n in rule.names if any(m != n for m in bounded))
    return tuple(out)


def broken_rule(values: Mapping, rules: tuple[Rule, ...] = RULES) -> Rule | None:
    """The first of ``rules`` the ``values`` break, or ``None``."""
    return next((rule for rule in rules if not rule.holds(values)), None)
