"""The classroom: a serving process's pages built in arrival order, off the event loop, and a pool of
pages built ahead for a class arriving together (performance only: stock mode, ``FTC_STOCK=1``, has none).

* :mod:`.policy` -- its figures, as data (``PULL_GRACE``, ``UPDATES_QUIET``, ``ARRIVING``, ``POOL_IDLE``, the headers);
* :mod:`.build` -- the build thread (``BUILDER``) and its switch interval;
* :mod:`.order` -- the GETs built one at a time in arrival order (:func:`serve_pages_in_order`);
* :mod:`.pool` -- the pages built ahead, handed out with a fresh token;
* :mod:`.demand` -- how many: the largest burst of the last hours, within a memory budget;
* :mod:`.pull_ahead` -- a pooled page's PULL-DOC-REPLY made in the build thread, sent in turn;
* :mod:`.arrange` -- what ``ftc-classroom`` asks of each process (:func:`arrange_pages`, from :func:`app.serve.pool_env`).

It reaches Panel's and Bokeh's internals only through the fence, :mod:`app.compat` (``server``, ``owner``).
"""
from __future__ import annotations

from .arrange import arrange_pages
from .build import BUILDER, handing_over_sooner
from .order import serve_pages_in_order
from .policy import (ARRIVING, BUILD_SWITCH_INTERVAL, POOL_HEADER, POOL_IDLE, POOL_TIMEOUT, PULL_GRACE,
                     SESSION_HEADER, UPDATES_QUIET)
from .pool import PAGES
from .pull_ahead import reply_made_ahead, serialise_ahead

__all__ = ["arrange_pages", "BUILDER", "handing_over_sooner", "serve_pages_in_order",
           "ARRIVING", "BUILD_SWITCH_INTERVAL", "POOL_HEADER", "POOL_IDLE", "POOL_TIMEOUT", "PULL_GRACE",
           "SESSION_HEADER", "UPDATES_QUIET", "PAGES", "reply_made_ahead", "serialise_ahead"]
