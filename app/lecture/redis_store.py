"""One lecture for pages in several processes or on several machines: a :class:`LectureStore` in Redis.

Keys (under ``prefix``, default :data:`PREFIX`) of one Redis database:

* ``{prefix}:lecture``: the :class:`~app.lecture.store.Lecture` as JSON. :meth:`RedisStore.change` reads
  it and writes the next version in one optimistic transaction (``WATCH``/``MULTI``, retried when
  another process changed it meanwhile), publishing the new snapshot on ``{prefix}:changes`` in the
  same transaction, so every process sees every version in order;
* ``{prefix}:votes:{poll}``: a hash voter -> answer (``HSET``: one vote per voter whichever process
  took it), kept :data:`KEEP_VOTES` s;
* ``{prefix}:pages:{process}``: a hash page -> following ("1"/"0") per process, which expires
  :data:`PRESENCE_TTL` s after that process's last heartbeat (every :data:`HEARTBEAT` s from its
  background thread), so a dead process's pages disappear; ``{prefix}:processes`` lists them (the
  count is one Lua script reading each process's hash: one Redis server, not a cluster).

Each store has one background thread: it listens on the channel (another process's change is handed
to this process's subscribers; its own were handed over at once by :meth:`RedisStore.change`) and
beats the heartbeat. When Redis cannot be reached, the store says so (:attr:`RedisStore.connected`,
and the last snapshot it knew handed to the subscribers again, so that pages can say so),
:meth:`~RedisStore.snapshot` gives that snapshot, :meth:`~RedisStore.here` and :meth:`~RedisStore.gone`
are kept for later, and the other methods raise :class:`~app.lecture.store.StoreUnavailable`; the
thread tries again every :data:`RETRY` s and, once Redis answers, puts this process's pages back and
hands the broker's snapshot to the subscribers.
"""
from __future__ import annotations

import contextlib
import dataclasses
import logging
import threading
import time
import uuid
from collections.abc import Callable

import redis

from .store import Lecture, LectureStore, StoreUnavailable, Subscribers, _checked

log = logging.getLogger(__name__)

PREFIX = "ftc:lecture"
HEARTBEAT = 1.0            # s between a process's heartbeats
PRESENCE_TTL = 5.0         # s after its last heartbeat that a process's pages are forgotten
RETRY = 0.5                # s between attempts to reach a Redis that went away
KEEP_VOTES = 24 * 3600     # s a poll's votes are kept (a day of class stays flat)
TIMEOUT = 2.0              # s for one command (a broker that hangs must not hang the pages)

_PRESENCE = """
local n, f = 0, 0
for _, p in ipairs(redis.call('SMEMBERS', KEYS[1])) do
  local key = ARGV[1] .. p
  if redis.call('EXISTS', key) == 0 then
    redis.call('SREM', KEYS[1], p)
  else
    for _, v in ipairs(redis.call('HVALS', key)) do
      n = n + 1
      if v == '1' then f = f + 1 end
    end
  end
end
return {n, f}
"""


class RedisStore(LectureStore):
    """A :class:`LectureStore` in the Redis at ``url`` (see the module's docstring).

    Parameters
    ----------
    url : str
        ``redis://[:PASSWORD@]HOST:PORT/DB``.
    prefix : str
        The keys' prefix (one lecture per prefix and database).
    prepare : callable, optional
        Called in the background thread with each change made by another process, before this process's
        subscribers are told (:func:`app.lecture.shared_run.share_run`: the run its followers will show,
        computed once for all of them); its failure is logged, and the subscribers are told even so.
    """

    def __init__(self, url: str, prefix: str = PREFIX, prepare: Callable[[Lecture], None] | None = None) -> None:
        self._prepare = prepare
        self._redis = redis.Redis.from_url(url, socket_timeout=TIMEOUT, socket_connect_timeout=TIMEOUT,
                                           decode_responses=True)
        self.prefix, self.process = prefix, uuid.uuid4().hex
        self._key, self._channel = f"{prefix}:lecture", f"{prefix}:changes"
        self._processes, self._pages_of = f"{prefix}:processes", f"{prefix}:pages:"
        self._presence = self._redis.register_script(_PRESENCE)
        self._lock = threading.RLock()
        self._pages: dict[str, bool] = {}
        self._subscribers = Subscribers()
        self._known = Lecture()
        self._delivered = -1
        self.connected = True
        self._stopped = threading.Event()
        self._thread: threading.Thread | None = None
        self._ready = threading.Event()

    # -- the interface ------------------------------------------------------------------------
    def snapshot(self) -> Lecture:
        try:
            text = self._call(self._redis.get, self._key)
        except StoreUnavailable:
            return self._known
        self._known = Lecture.from_json(text) if text else Lecture()
        return self._known

    def change(self, **fields) -> Lecture:
        fields = _checked(fields)
        self._start()

        def step(pipe: redis.client.Pipeline) -> Lecture:
            text = pipe.get(self._key)
            old = Lecture.from_json(text) if text else Lecture()
            new = dataclasses.replace(old, **fields, version=old.version + 1)
            pipe.multi()
            pipe.set(self._key, new.to_json())
            pipe.publish(self._channel, f"{self.process} {new.to_json()}")
            return new

        new = self._call(self._redis.transaction, step, self._key, value_from_callable=True)
        self._known = new
        self._deliver(new)
        return new

    def vote(self, poll: str, voter: str, answer: str) -> None:
        key = f"{self.prefix}:votes:{poll}"
        pipe = self._redis.pipeline()
        pipe.hset(key, voter, answer)
        pipe.expire(key, KEEP_VOTES)
        self._call(pipe.execute)

    def tally(self, poll: str) -> dict[str, int]:
        votes = self._call(self._redis.hvals, f"{self.prefix}:votes:{poll}")
        return {answer: votes.count(answer) for answer in sorted(set(votes))}

    def here(self, page: str, following: bool) -> None:
        self._start()
        with self._lock, self._later():
            self._pages[page] = bool(following)
            pipe = self._redis.pipeline()
            pipe.hset(self._pages_of + self.process, page, "1" if following else "0")
            self._keep_alive(pipe)
            self._call(pipe.execute)

    def gone(self, page: str) -> None:
        with self._lock, self._later():
            if self._pages.pop(page, None) is not None:
                self._call(self._redis.hdel, self._pages_of + self.process, page)

    def presence(self) -> tuple[int, int]:
        n, following = self._call(self._presence, keys=[self._processes], args=[self._pages_of])
        return int(n), int(following)

    def subscribe(self, callback: Callable[[Lecture], None]) -> Callable[[], None]:
        self._start()
        return self._subscribers.add(callback)

    def close(self) -> None:
        """Stop the background thread and take this process's pages off (a clean exit)."""
        self._stopped.set()
        if self._thread is not None:
            self._thread.join(timeout=TIMEOUT + RETRY + 1)
        try:
            self._redis.delete(self._pages_of + self.process)
            self._redis.srem(self._processes, self.process)
        except redis.RedisError:
            pass
        self._redis.close()

    # -- inside -------------------------------------------------------------------------------
    def _call(self, function, *args, **kwargs):
        """``function(*args, **kwargs)`` against Redis; :class:`StoreUnavailable` when it cannot be reached."""
        try:
            result = function(*args, **kwargs)
        except (redis.ConnectionError, redis.TimeoutError, redis.BusyLoadingError) as down:
            self._went_away(down)
            raise StoreUnavailable(f"the lecture's broker (Redis) cannot be reached: {down}") from None
        return result

    @contextlib.contextmanager
    def _later(self):
        """A change of this process's pages while Redis is away: kept here, put back on rejoining."""
        try:
            yield
        except StoreUnavailable:
            pass

    def _went_away(self, why: Exception) -> None:
        if not self.connected:
            return
        log.warning("the lecture's broker (Redis) went away (%s): this process's pages go on alone", why)
        self.connected = False
        self._deliver(self._known, again=True)      # the pages say that they are alone

    def _keep_alive(self, pipe: redis.client.Pipeline) -> None:
        pipe.pexpire(self._pages_of + self.process, int(PRESENCE_TTL * 1000))
        pipe.sadd(self._processes, self.process)

    def _deliver(self, lecture: Lecture, again: bool = False) -> None:
        """Hand ``lecture`` to the subscribers unless a later version was handed already (``again``:
        whatever the version, after the broker came back: it may have lost its state)."""
        with self._lock:
            if lecture.version <= self._delivered and not again:
                return
            self._delivered = lecture.version
            subscribers = self._subscribers()
        for callback in subscribers:
            try:
                callback(lecture)
            except Exception:              # one page's failure must not keep the others from the lecture
                log.exception("a lecture subscriber failed")

    def _start(self) -> None:
        """Start the background thread once, subscribed before this returns (a change made after this
        call by another process reaches the subscribers)."""
        with self._lock:
            if self._thread is not None:
                return
            self._thread = threading.Thread(target=self._run, daemon=True, name="lecture-broker")
            self._thread.start()
        self._ready.wait(TIMEOUT + 1)

    def _run(self) -> None:
        """The background thread: listen to the changes and beat, reconnecting while Redis is away."""
        while not self._stopped.is_set():
            pubsub = self._redis.pubsub(ignore_subscribe_messages=True)
            try:
                pubsub.subscribe(self._channel)
                self._ready.set()
                self._listen(pubsub)
            except (redis.ConnectionError, redis.TimeoutError, redis.BusyLoadingError, StoreUnavailable) as down:
                self._went_away(down)
                self._ready.set()
                self._stopped.wait(RETRY)
            finally:
                pubsub.close()

    def _listen(self, pubsub: redis.client.PubSub) -> None:
        beat = 0.0
        while not self._stopped.is_set():
            if not self.connected:
                self._rejoin()
            message = pubsub.get_message(timeout=min(RETRY, HEARTBEAT))
            if message is not None and message["type"] == "message":
                origin, _, text = message["data"].partition(" ")
                if origin != self.process:
                    self._known = lecture = Lecture.from_json(text)
                    if self._prepare is not None and lecture.version > self._delivered:
                        try:
                            self._prepare(lecture)
                        except Exception:
                            log.exception("preparing another process's lecture change failed")
                    self._deliver(lecture)
            if time.monotonic() - beat >= HEARTBEAT:
                self._beat()
                beat = time.monotonic()

    def _beat(self) -> None:
        """This process is alive: its pages are kept (and put back if the broker lost them)."""
        with self._lock:
            if not self._pages:
                return
            pipe = self._redis.pipeline()
            pipe.exists(self._pages_of + self.process)
            self._keep_alive(pipe)
            if not pipe.execute()[0]:
                self._put_pages()

    def _put_pages(self) -> None:
        with self._lock:
            pipe = self._redis.pipeline()
            pipe.delete(self._pages_of + self.process)
            if self._pages:
                pipe.hset(self._pages_of + self.process,
                          mapping={page: "1" if f else "0" for page, f in self._pages.items()})
                self._keep_alive(pipe)
            pipe.execute()

    def _rejoin(self) -> None:
        """Redis answers again: this process's pages are put back, the subscribers get its snapshot."""
        self._put_pages()
        text = self._redis.get(self._key)
        self.connected = True
        log.warning("the lecture's broker (Redis) is back: this process's pages rejoin the lecture")
        self._known = lecture = Lecture.from_json(text) if text else Lecture()
        self._deliver(lecture, again=True)
