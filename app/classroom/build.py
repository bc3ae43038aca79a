"""The build thread: one page at a time, handing the interpreter over sooner while it builds."""
from __future__ import annotations

import sys
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager

from .policy import BUILD_SWITCH_INTERVAL

BUILDER = ThreadPoolExecutor(max_workers=1, thread_name_prefix="ftc-build")
"""The thread in which every page of this process is built (and a pooled page's reply made)."""


@contextmanager
def handing_over_sooner() -> Iterator[None]:
    """While a page is built, the threads waiting for the interpreter (the event loop, the students'
    runs) wait at most :data:`BUILD_SWITCH_INTERVAL` for the build thread to hand it over: while a
    class arrives, the in-class updates' p50 halves (bench/bench_classroom.py)."""
    idle = sys.getswitchinterval()
    sys.setswitchinterval(BUILD_SWITCH_INTERVAL)
    try:
        yield
    finally:
        sys.setswitchinterval(idle)
