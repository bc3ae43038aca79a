"""Canaries for app/compat.py: each private or patched upstream name it relies on, against the
real upstream object, so that an upgrade of Panel, Bokeh or Tornado that moves one fails here."""
from __future__ import annotations

import inspect
import os
import subprocess
import sys
import weakref
from pathlib import Path

from bokeh.server.contexts import BokehSessionContext
from bokeh.server.session import ServerSession
from bokeh.server.tornado import BokehTornado
from panel.io.application import Application
from panel.io.server import DocHandler
from panel.io.state import state

ROOT = Path(__file__).resolve().parents[1]


# -- classroom: pages built in arrival order, off the event loop -----------------------------------

def test_panel_builds_the_page_in_the_handlers_get_session():
    assert inspect.iscoroutinefunction(inspect.unwrap(DocHandler.get))
    assert inspect.iscoroutinefunction(inspect.unwrap(DocHandler.get_session))
    assert "await self.get_session()" in inspect.getsource(DocHandler.get)
    assert "self.write(page)" in inspect.getsource(DocHandler.get)


def test_bokeh_awaits_the_session_created_hook_before_building_on_the_loop():
    source = inspect.getsource(__import__("bokeh.server.contexts", fromlist=["x"]).ApplicationContext
                               .create_session_if_needed)
    assert source.index("await self._application.on_session_created") < source.index(
        "self._application.initialize_document(doc)")
    assert inspect.iscoroutinefunction(Application.on_session_created)
    assert "_document" in inspect.getsource(BokehSessionContext.__init__)


def test_panel_keys_a_documents_thread_on_state_thread_id():
    assert isinstance(state._thread_id_, weakref.WeakKeyDictionary)
    assert "state._thread_id_[doc] = threading.get_ident()" in inspect.getsource(Application.initialize_document)


def test_bokeh_pull_is_a_classmethod_awaited_per_message():
    assert isinstance(inspect.getattr_static(ServerSession, "pull"), classmethod)
    assert hasattr(ServerSession, "block_expiration") and hasattr(ServerSession, "unblock_expiration")
    assert "session_token_expiration" in inspect.signature(BokehTornado.__init__).parameters


def test_installed_once_and_idempotent():
    """In a process of its own: the patches stay out of this one, whose canaries read upstream."""
    code = """
import inspect
from bokeh.server.session import ServerSession
from panel.io.application import Application
from panel.io.server import DocHandler
from app import compat
upstream = DocHandler.get
compat.serve_pages_in_order()
get, initialize = DocHandler.get, Application.initialize_document
compat.serve_pages_in_order()
assert get is not upstream and DocHandler.get is get and Application.initialize_document is initialize
assert isinstance(inspect.getattr_static(ServerSession, "pull"), classmethod)
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert done.returncode == 0, done.stderr
