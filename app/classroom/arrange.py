"""A serving process's pages as ``ftc-classroom`` asked, through the environment (:func:`app.serve.pool_env`)."""
from __future__ import annotations

import os
from collections.abc import Mapping


def arrange_pages(environ: Mapping[str, str] = os.environ) -> None:
    """In a serving process: build pages in arrival order, and keep the pool that
    :func:`app.serve.pool_env` asked for (none without it; its memory budget ``FTC_POOL_MB``, none without
    it), built while students arrive or the students' updates leave the worker pool quiet, each frozen once
    built (:func:`app.memory.keep_long_lived`)."""
    from ..jobs import WORKERS
    from ..memory import keep_long_lived
    from . import order

    order.serve_pages_in_order(pool=int(environ.get("FTC_POOL", "0") or 0), url=environ.get("FTC_POOL_URL", ""),
                               host=environ.get("FTC_POOL_HOST", ""), updates_quiet=WORKERS.quiet_for,
                               after_build=keep_long_lived,
                               budget_mb=float(environ.get("FTC_POOL_MB", "inf") or "inf"))
