"""Stock mode (``FTC_STOCK=1``): the page served by Panel's and Bokeh's own code, with none of the
performance patches of :mod:`app.compat` and no pool of pages built ahead (:mod:`app.classroom`).

The fences that the page's behaviour needs stay: a held block's changes as one patch (:mod:`app.hold`:
Panel's own hold can lose a patch), the session's owner (:mod:`app.lecture`), the text panes' update
(:class:`app.compat.KeptStyleSheets`: Panel's own points a hidden tab's loading.css at its CDN, which a
classroom without internet cannot load; stock mode found it) and the accessibility script
(:mod:`app.compat.aria`). A Panel or Bokeh upgrade runs the browser suite in stock mode first
(``pytest --stock -m stock``, docs/design.md): what fails there is the upgrade, not a patch.
"""
from __future__ import annotations

import os
from collections.abc import Mapping

STOCK_ENV = "FTC_STOCK"


def stock_mode(environ: Mapping[str, str] = os.environ) -> bool:
    """Whether ``environ`` asks for stock mode (``FTC_STOCK=1``; ``0`` or unset: the patched page).

    Raises
    ------
    ValueError
        ``FTC_STOCK`` is set to anything but ``0`` or ``1``.
    """
    value = environ.get(STOCK_ENV, "").strip()
    if value not in ("", "0", "1"):
        raise ValueError(f"{STOCK_ENV} = {value!r} is not allowed: it must be 0 (patched, the default) or 1 (stock)")
    return value == "1"
