"""Panel's session owner: the browser a served page belongs to (:mod:`app.lecture`, :mod:`app.classroom`).

``pn.state.user`` is the user of Panel's OAuth cookie (None under :mod:`app.guard`, which has none); the
user a session is bound to is the one the auth module's ``get_user_async`` gave (the browser's digest),
which Panel keeps as the private ``_panel_session_user`` of the session context's request (its
``RequestProxy``), set by ``panel.io.server.bind_request_user`` (not in Panel's documented API). No public
API reads it or binds a session made for one request to another request's user.
"""
from __future__ import annotations

from bokeh.document import Document
from bokeh.server.session import ServerSession


def session_user(doc: Document | None) -> str | None:
    """The user (app.guard: the browser's digest) that ``doc``'s served session is bound to, or None
    (not served, or served without an auth module)."""
    context = doc.session_context if doc is not None else None
    user = getattr(context.request, "_panel_session_user", None) if context is not None else None
    return user if isinstance(user, str) else None


def hand_over(session: ServerSession, user: str | None) -> None:
    """Bind ``session`` (built for another request: a page built ahead) to ``user``, as Panel binds a
    session to the user of the request that created it (``bind_request_user``): :mod:`app.guard` refuses
    the websocket of any other browser."""
    from panel.io.server import bind_request_user

    bind_request_user(session.document.session_context.request, user)
