"""app.compat.refs: PATCH-DOC messages without the map of every synced reference, the same messages."""
import inspect

import importlib
import numpy as np
import pytest
from bokeh.core.serialization import Buffer, Serializer
from bokeh.document import Document
from bokeh.models import ColumnDataSource, Label, Span
from bokeh.plotting import figure
from bokeh.protocol import Protocol

from app.compat.refs import SyncedRefsSerializer, refer_to_synced_models

# the module, not the message class of the same name that bokeh.protocol.messages exports
patch_doc = importlib.import_module("bokeh.protocol.messages.patch_doc")


def test_canary_patch_doc_makes_its_serializer_from_the_synced_references_and_flushes_by_has_ref():
    source = inspect.getsource(patch_doc.patch_doc.create)
    assert "Serializer(references=doc.models.synced_references)" in source
    assert "doc.models.flush_synced(lambda model: not serializer.has_ref(model))" in source
    assert patch_doc.Serializer in (Serializer, SyncedRefsSerializer)


def test_canary_upstream_serializer_maps_every_reference_and_asks_get_ref_for_each_object():
    span = Span()
    upstream = Serializer(references={span})
    assert upstream._references == {id(span): span.ref}        # the map the fence avoids building
    assert "self.get_ref(obj)" in inspect.getsource(Serializer.encode)
    assert set(inspect.signature(Serializer.__init__).parameters) == {"self", "references", "deferred",
                                                                    "check_circular"}


def synced_page() -> tuple[Document, ColumnDataSource, figure]:
    """A document whose models the browser has (synced), with a plot and its source."""
    doc = Document()
    source = ColumnDataSource({"t": np.arange(5.0), "y": np.zeros(5)})
    p = figure()
    p.line("t", "y", source=source)
    doc.add_root(p)
    doc.models.flush_synced()
    return doc, source, p


def plain(rep):
    """``rep`` with each buffer as its bytes (a buffer's id is new with each serializer)."""
    if isinstance(rep, Buffer):
        return ("buffer", bytes(rep.data))
    if isinstance(rep, dict):
        return {k: plain(v) for k, v in rep.items()}
    if isinstance(rep, (list, tuple)):
        return [plain(v) for v in rep]
    return rep


def message(doc: Document, events, serializer: type) -> tuple[dict, list, set]:
    """The PATCH-DOC of ``events`` made with ``serializer``: its content (buffers as their bytes), its
    buffers' bytes, and the models still new after it (the document's new models put back as they
    were before)."""
    new_before = set(doc.models._new_models)
    original = patch_doc.Serializer
    patch_doc.Serializer = serializer
    try:
        msg = Protocol().create("PATCH-DOC", events)
    finally:
        patch_doc.Serializer = original
    still_new = doc.models._new_models
    doc.models._new_models = new_before
    return plain(msg.content), [bytes(b.data) for b in msg.buffers], set(still_new)


def test_a_patch_with_data_synced_and_new_models_is_the_same_message():
    doc, source, p = synced_page()
    events = []
    doc.on_change(events.append)
    source.data = {"t": np.linspace(0, 1, 7), "y": np.ones(7)}          # arrays: buffers, not references
    label = Label(x=1, y=2, text="arrival 1.0 s")                         # a new model, sent whole
    p.add_layout(label)
    p.title.text = "run"                                                  # a synced model's change
    assert label in doc.models._new_models
    upstream = message(doc, events, Serializer)
    fenced = message(doc, events, SyncedRefsSerializer)
    assert fenced == upstream
    assert label not in upstream[2]                                      # sent: no longer new
    assert str(p.id) in str(upstream[0]) and "arrival 1.0 s" in str(upstream[0])


def test_synced_models_are_referred_to_and_other_objects_are_not():
    span, other = Span(), Span()
    serializer = SyncedRefsSerializer(references={span})
    assert serializer.has_ref(span) and serializer.get_ref(span) == span.ref
    assert not serializer.has_ref(other) and serializer.get_ref(other) is None
    for unhashable in ([1, 2], {"a": 1}, np.zeros(3)):
        assert serializer.get_ref(unhashable) is None and not serializer.has_ref(unhashable)
    serializer.encode(other)                                             # encoding adds its reference
    assert serializer.has_ref(other) and serializer.get_ref(other) == other.ref


@pytest.fixture
def restored_patch_doc():
    original = patch_doc.Serializer
    yield
    patch_doc.Serializer = original


def test_refer_to_synced_models_puts_the_serializer_in_patch_doc(restored_patch_doc):
    refer_to_synced_models()
    assert patch_doc.Serializer is SyncedRefsSerializer
