"""Checks of the library's arguments that are not :class:`~ftc_core.Scenario` parameters."""
from __future__ import annotations


def require(name: str, value, kind: type | tuple[type, ...]) -> None:
    """Raise ``TypeError`` naming the argument ``name`` unless ``value`` is a ``kind`` (or one of them)."""
    if not isinstance(value, kind):
        kinds = " or ".join(k.__name__ for k in (kind if isinstance(kind, tuple) else (kind,)))
        article = "an" if kinds[0].lower() in "aeiou" else "a"
        raise TypeError(f"{name} must be {article} {kinds}, got {type(value).__name__} {value!r:.80}")
