"""Bokeh's PATCH-DOC messages without the map of every synced model's reference, fenced here.

Measured on bokeh 3.9.2 (:data:`app.compat.MEASURED_ON`; ``pyproject.toml`` pins its minor version);
``tests/test_app_compat_refs.py`` has the canary against the real upstream objects.

Why: ``bokeh.protocol.messages.patch_doc.create`` makes its ``Serializer`` with
``references=doc.models.synced_references``, and ``Serializer.__init__`` turns that set into a
dictionary of every model's ``Model.ref`` (``{id(obj): obj.ref for obj in references}``), for each
message, however small: about 1500 models on a dashboard's page, 13 % of a lecture follower's
update in a profile (docs/journal.md). The serializer asks it only for the models it meets
(``get_ref`` in ``encode``, ``has_ref`` in ``flush_synced``), a handful per patch.

What: :class:`SyncedRefsSerializer` answers those questions from the set itself (a model of the
set is referred to by its ``ref``, made when asked), the references added while encoding kept
as upstream keeps them. :func:`refer_to_synced_models` has ``patch_doc`` use it. Without it the
messages are the same (the canary compares them), only dearer.
"""
from __future__ import annotations

import importlib
from typing import Any

from bokeh.core.serialization import Ref, Serializer
from bokeh.model import Model

# the module, not the message class of the same name that bokeh.protocol.messages exports
patch_doc = importlib.import_module("bokeh.protocol.messages.patch_doc")


class SyncedRefsSerializer(Serializer):
    """Bokeh's ``Serializer`` that refers to the models of ``references`` without a map of their refs.

    Parameters
    ----------
    references : set of bokeh.model.Model
        The models the browser has already (``doc.models.synced_references``): encoded as their
        references.
    deferred, check_circular : bool
        As upstream's.
    """

    def __init__(self, *, references: set[Model] = frozenset(), deferred: bool = True,
                 check_circular: bool = False) -> None:
        super().__init__(deferred=deferred, check_circular=check_circular)
        self._synced = references

    def has_ref(self, obj: Any) -> bool:
        return id(obj) in self._references or (isinstance(obj, Model) and obj in self._synced)

    def get_ref(self, obj: Any) -> Ref | None:
        ref = self._references.get(id(obj))
        if ref is None and isinstance(obj, Model) and obj in self._synced:
            return obj.ref
        return ref


def refer_to_synced_models() -> None:
    """Have Bokeh's PATCH-DOC messages made with :class:`SyncedRefsSerializer` (once per process)."""
    patch_doc.Serializer = SyncedRefsSerializer
