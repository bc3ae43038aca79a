"""Checks of the library's arguments that are not :class:`~ftc_core.Scenario` parameters."""
from __future__ import annotations


def require(name: str, value, kind: type) -> None:
    """Raise ``TypeError`` naming the argument ``name`` unless ``value`` is a ``kind``."""
    if not isinstance(value, kind):
        raise TypeError(f"{name} must be a {kind.__name__}, got {type(value).__name__} {value!r:.80}")
