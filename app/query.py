"""The values of a shared link (``/main?Tf=5&fa1=0.3``), read strictly, each refusal named.

Panel's :class:`~panel.io.location.Location` reads a query leniently: ``true``
becomes the number 1, a repeated name keeps its last value, and a value its
parameter refuses is dropped without a word. :func:`read_link` reads the raw
query string instead: each value is parsed by the kind of its parameter (a
real number, an integer, ``true``/``false``, one of a list), a name given
twice with different values is refused, and each refusal names the parameter
by its label and says what it accepts. :func:`kept_link` is the query string
to show once the values are applied (the values kept, other names as given).
"""
from __future__ import annotations

import json
import math
import urllib.parse
from collections.abc import Callable, Mapping

import param

from ftc_core.scenario import Registered

BOOLEANS = {"true": True, "false": False}


def _options(p: param.Selector) -> list:
    """The values of selector ``p``: a registry's names now for a :class:`ftc_core.scenario.Registered`."""
    return p.choices() if isinstance(p, Registered) else list(p.objects)


def accepted(p: param.Parameter, bounds: tuple[float, float] | None = None) -> str:
    """What parameter ``p`` accepts in a link (with ``bounds``, the range of a number)."""
    whole = isinstance(p, param.Integer)
    text = (lambda x: str(int(x))) if whole else (lambda x: f"{x:g}")
    span = f" in [{text(bounds[0])}, {text(bounds[1])}]" if bounds is not None else ""
    if isinstance(p, param.Boolean):
        return "true or false"
    if isinstance(p, param.Selector):
        return "one of " + ", ".join(map(str, _options(p)))
    if whole:
        return "a whole number" + span
    if isinstance(p, param.Number):
        return "a number" + span
    return "a text"


def parse_value(p: param.Parameter, text: str) -> object:
    """``text`` as a value of the kind of ``p``; ``ValueError`` if it is not one (the range is
    checked later, by the parameter itself)."""
    if isinstance(p, param.Boolean):
        if text.lower() in BOOLEANS:
            return BOOLEANS[text.lower()]
    elif isinstance(p, param.Selector):
        for option in _options(p):
            if str(option) == text:
                return option
    elif isinstance(p, param.Integer):
        if text.strip().lstrip("+-").isdigit():
            return int(text)
    elif isinstance(p, param.Number):
        value = float(text)                 # ValueError for 'true', '', 'abc'
        if math.isfinite(value):
            return value
    else:
        return text
    raise ValueError(f"{text!r} is not {accepted(p)}")


def read_link(search: str, parameters: Mapping[str, param.Parameter],
              bounds: Callable[[str], tuple[float, float] | None]) -> tuple[dict, list[str]]:
    """The values of ``parameters`` (by query name) in the query string ``search``, and the
    refusals: a value not of its parameter's kind, or a name given more than once with different
    values. ``bounds(name)`` is the range a number may take now (for the message)."""
    values, refused = {}, []
    for name, texts in urllib.parse.parse_qs(search.lstrip("?"), keep_blank_values=True).items():
        p = parameters.get(name)
        if p is None:
            continue
        label = p.label or name
        if len(set(texts)) > 1:
            refused.append(f"{label} is given {len(texts)} times ({', '.join(map(repr, texts))}): "
                           f"give it once, as {accepted(p, bounds(name))}")
            continue
        try:
            values[name] = parse_value(p, texts[0])
        except ValueError:
            refused.append(f"{label} = {texts[0]!r} is not allowed: it must be {accepted(p, bounds(name))}")
    return values, refused


def link_text(p: param.Parameter, value: object) -> str:
    """``value`` of parameter ``p`` as a link writes it (JSON unless it serializes to text)."""
    value = p.serialize(value)
    return value if isinstance(value, str) else json.dumps(value)


def values_link(values: Mapping[str, object], parameters: Mapping[str, param.Parameter]) -> str:
    """The query string that gives each of ``parameters`` its value in ``values`` where that is not
    its default (``""`` for the defaults): the link of a scenario, read back by :func:`read_link`."""
    pairs = [(k, link_text(p, values[k])) for k, p in parameters.items() if values[k] != p.default]
    return "?" + urllib.parse.urlencode(pairs) if pairs else ""


def kept_link(search: str, shown: Mapping[str, str]) -> str:
    """``search`` with each name of ``shown`` given once, with its value there; other names as they were."""
    pairs, seen = [], set()
    for name, text in urllib.parse.parse_qsl(search.lstrip("?"), keep_blank_values=True):
        if name not in shown:
            pairs.append((name, text))
        elif name not in seen:
            seen.add(name)
            pairs.append((name, shown[name]))
    return "?" + urllib.parse.urlencode(pairs) if pairs else ""


def updated_link(search: str, shown: Mapping[str, str], defaults: Mapping[str, str]) -> str:
    """``search`` with each name of ``shown`` given once, with its text there (:func:`kept_link`), and
    each name of ``shown`` that ``search`` lacks added where its text is not its ``defaults`` text."""
    given = {name for name, _ in urllib.parse.parse_qsl(search.lstrip("?"), keep_blank_values=True)}
    pairs = urllib.parse.parse_qsl(kept_link(search, shown).lstrip("?"), keep_blank_values=True)
    pairs += [(k, t) for k, t in shown.items() if k not in given and t != defaults[k]]
    return "?" + urllib.parse.urlencode(pairs) if pairs else ""
