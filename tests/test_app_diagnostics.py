"""app/diagnostics.py: the loopback count of what the server holds counts the objects app.memory froze too
(its handler, on loopback only, is tested against a served page in tests/browser/test_classroom_server.py)."""
from __future__ import annotations

import gc

from bokeh.document import Document

from app import memory
from app.diagnostics import live_counts


def test_the_count_is_the_same_whether_the_documents_are_frozen_or_not():
    docs = [Document() for _ in range(3)]
    try:
        before = live_counts()["documents"]
        memory.keep_long_lived()                       # as a page built ahead, once in the pool
        frozen = gc.get_freeze_count()
        assert live_counts()["documents"] == before >= len(docs)
        assert gc.get_freeze_count() >= frozen > 0     # still frozen once counted
    finally:
        gc.unfreeze()
