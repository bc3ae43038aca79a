"""The pool's size (app/classroom/demand.py) and its building towards it (app/classroom/pool.py): the size the
class needed within the memory budget; a burst's pages built while it arrives, to whoever waits first."""
import asyncio
import math
from concurrent.futures import ThreadPoolExecutor

import pytest

from app.classroom.demand import PAGE_MB, Demand, largest_burst, target_size

HALL = [0.6 * k for k in range(100)]                         # 100 students over 60 s (issue 32)


def test_the_largest_burst_counts_arrivals_within_one_window():
    assert largest_burst([]) == 0
    assert largest_burst([5.0]) == 1
    assert largest_burst([0.0, 59.9, 60.0, 61.0], window_s=60.0) == 3      # [59.9, 119.9) holds the last three
    assert largest_burst([30.0, 0.0, 10.0, 20.0], window_s=15.0) == 2      # any order
    assert largest_burst([1.0] * 30, window_s=1.0) == 30                    # thirty at once


def test_after_a_burst_the_pool_grows_to_what_the_class_needed():
    assert target_size(HALL, now=120.0, budget_mb=10_000, floor=30) == 100
    assert target_size([0.0, 1.0], now=120.0, budget_mb=10_000, floor=30) == 30   # the floor stays
    assert target_size(HALL, now=120.0, budget_mb=math.inf) == 100                # no budget: no limit


def test_the_budget_caps_the_pool_floor_included():
    assert target_size(HALL, now=120.0, budget_mb=45 * PAGE_MB + 1) == 45
    assert target_size([], now=0.0, budget_mb=2 * PAGE_MB, floor=30) == 2
    assert target_size(HALL, now=120.0, budget_mb=0) == 0


def test_an_old_burst_is_forgotten():
    assert target_size(HALL, now=5 * 3600.0, budget_mb=10_000, floor=10, horizon_s=4 * 3600.0) == 10
    later = [5 * 3600.0 + k for k in range(12)]                            # a smaller class now
    assert target_size(HALL + later, now=5 * 3600.0 + 20, budget_mb=10_000, horizon_s=4 * 3600.0) == 12


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"budget_mb": -1.0}, "budget_mb"), ({"budget_mb": float("nan")}, "budget_mb"),
    ({"page_mb": 0.0}, "page_mb"), ({"floor": -1}, "floor"), ({"floor": 2.5}, "floor"),
    ({"window_s": 0.0}, "window_s"), ({"horizon_s": -5.0}, "horizon_s")])
def test_bad_settings_are_refused_by_name(kwargs, name):
    with pytest.raises(ValueError, match=name):
        target_size([1.0, 2.0], now=3.0, **{"budget_mb": 100.0, **kwargs})


def test_demand_keeps_the_requests_of_its_horizon_only():
    demand = Demand(budget_mb=10 * PAGE_MB, horizon_s=100.0)
    for t in HALL:
        demand.arrived(t)
    assert demand.target(60.0, floor=3) == 10                              # the budget caps the hall's 100
    demand.arrived(500.0)
    assert list(demand.times) == [500.0] and demand.target(500.0, floor=3) == 3   # a day stays bounded
    with pytest.raises(ValueError, match="budget_mb"):
        Demand(budget_mb=-1)


def test_a_pool_covers_a_class_as_large_as_the_largest_before_it():
    demand = Demand()
    for t in HALL[:40]:                                       # the first class, 40 in: no class before it
        demand.arrived(t)
    assert not demand.covers(24.0, pooled=60)                 # the floor is a guess: build while they arrive
    for t in HALL:
        demand.arrived(t + 3600.0)                            # an hour later a hall of 100 ...
    later = [t + 7200.0 for t in HALL[:30]]                   # ... and the next lecture's first 30
    for t in later:
        demand.arrived(t)
    assert demand.covers(later[-1], pooled=70)                # 30 in, 70 ready: the rest of a hall of 100
    assert not demand.covers(later[-1], pooled=60)            # 10 short: build while they arrive
    for t in [7200.0 + 18.0 + 0.3 * k for k in range(71)]:
        demand.arrived(t)                                     # 101 now: larger than any before
    assert not demand.covers(7200.0 + 39.0, pooled=500)


# -- the pool builds towards the demand, and hands a page built to the first student waiting --------------

class Built:
    code, reason = 200, "OK"

    def __init__(self, body: bytes) -> None:
        self.body = body


class Session:
    def __init__(self, k: int) -> None:
        self.id, self.token = f"s{k}", f"token-{k}"

    def unblock_expiration(self) -> None:
        pass


def pool_serving(monkeypatch, size: int, budget_mb: float = math.inf, fail_after: int | None = None):
    """A ``_Pages`` whose own requests 'build' a page in 0.01 s (its session set as ``ahead``, as
    ``app.classroom.order.answer_page`` does), failing after ``fail_after`` builds."""
    from tornado.httpclient import AsyncHTTPClient

    from app.classroom.pool import _Pages

    pages, built = _Pages(), []

    async def fetch(self, url, **kwargs):
        await asyncio.sleep(0.01)
        if fail_after is not None and len(built) >= fail_after:
            return type("Refused", (), {"code": 503, "reason": "refused by the test", "body": b""})()
        session = Session(len(built))
        built.append(session)
        pages.ahead = session
        return Built(f'{{"token":"{session.token}"}}'.encode())

    monkeypatch.setattr(AsyncHTTPClient, "fetch", fetch)
    pages.size, pages.url = size, "http://127.0.0.1:9/main"
    pages.demand = Demand(budget_mb)
    return pages, built


def run_apart(coro):
    """``asyncio.run(coro)`` in a thread of its own (the browser tests may leave a loop in this one)."""
    with ThreadPoolExecutor(max_workers=1) as pool:
        return pool.submit(asyncio.run, coro).result()


async def settled(pages) -> None:
    for _ in range(500):
        await asyncio.sleep(0.01)
        if not pages.refilling:
            return
    raise AssertionError("the pool kept building")


def test_a_burst_grows_the_pool_to_its_size_within_the_budget(monkeypatch):
    pages, built = pool_serving(monkeypatch, size=2, budget_mb=5 * PAGE_MB)

    async def run() -> list[int]:
        sizes = []
        await pages.refill()
        sizes.append(len(pages.pool))                         # the floor, --pool
        for _ in range(8):                                    # a class of 8 takes its pages
            pages.asked()
            assert await pages.next_ready() is not None
        await settled(pages)
        sizes.append(len(pages.pool))                         # towards 8, but 5 fill the budget
        return sizes

    assert run_apart(run()) == [2, 5]
    assert len(built) == 2 + 6 + 5        # the floor, one for each of the six who found the pool empty, the pool


def test_a_student_who_finds_the_pool_empty_takes_the_next_page_built(monkeypatch):
    pages, built = pool_serving(monkeypatch, size=1)

    async def run():
        first = [pages.next_ready() for _ in range(3)]        # three at once, the pool not built yet
        got = await asyncio.gather(*first)
        await settled(pages)
        return got

    got = run_apart(run())
    assert [r.session.id for r in got] == ["s0", "s1", "s2"]  # in the order they came, none built twice
    assert len(built) == 4 and len(pages.pool) == 1


def test_students_waiting_when_the_pool_stops_build_their_own(monkeypatch):
    pages, built = pool_serving(monkeypatch, size=2, fail_after=1)

    async def run():
        return await asyncio.gather(*(pages.next_ready() for _ in range(3)))

    got = run_apart(run())
    assert got[0].session.id == "s0" and got[1:] == [None, None]   # None: app.classroom.order builds theirs
    assert not pages.waiting and not pages.refilling


def test_without_a_pool_nobody_waits(monkeypatch):
    pages, built = pool_serving(monkeypatch, size=0)

    async def run():
        pages.asked()
        return await pages.next_ready()

    assert run_apart(run()) is None and built == [] and not pages.waiting


def test_a_class_the_pool_covers_takes_its_pages_without_a_build_in_the_students_short_pauses(monkeypatch):
    import time

    from app.classroom.policy import POOL_IDLE, UPDATES_QUIET

    pages, built = pool_serving(monkeypatch, size=3)
    quiet = [float("inf")]
    pages.updates_quiet = lambda: quiet[0]

    async def run():
        await pages.refill()                                  # the floor, 3, built before any class
        now = time.monotonic()
        for t in (now - 600.0, now - 599.0, now - 598.0):     # a class of 3 came ten minutes ago
            pages.demand.arrived(t)
        quiet[0] = UPDATES_QUIET                              # the students in pause briefly only
        pages.asked()                                         # the next class's first student
        assert (await pages.next_ready()).session.id == "s0"  # from the pool: 2 left cover the rest
        for _ in range(5):
            await asyncio.sleep(0.06)
        before = len(built)
        quiet[0] = POOL_IDLE                                  # a longer pause: the pool is built again
        await settled(pages)
        return before

    assert run_apart(run()) == 3 and len(built) == 4 and len(pages.pool) == 3
