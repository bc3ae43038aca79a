"""Serve the dashboard to a whole class on the local network (``make classroom``).

``python -m app.serve [--port 5006] [--procs N] [--pool K] [--pool-memory MB] [--broker URL] [--lecturer-key KEY]
[--lesson FILE] [--lecture-dir DIR]`` prints the URL that students open and the lecturer's link
(:mod:`app.lecture.launch`), then runs ``panel serve app/main.py`` with the options of :func:`classroom_args`, or N such
processes behind HAProxy (:func:`proxy_config`), each keeping K pages built ahead (:func:`pool_env`), more after a
larger class came (:mod:`app.classroom.demand`) within MB in all, sharing one lecture in Redis
(:mod:`app.lecture.broker`) and kept running (:mod:`app.supervise`).
"""
from __future__ import annotations

import argparse
import ipaddress
import os
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from collections.abc import Mapping, Sequence
from pathlib import Path

from bokeh.util.token import generate_secret_key

from .lecture import launch

APP = Path(__file__).resolve().parent / "main.py"
GUARD = Path(__file__).resolve().parent / "guard.py"
DEFAULT_PORT = 5006
CLASS_SIZE = 30             # students who may open the link at once: pages built ahead by default (~9 MB each)
POOL_MEMORY_SHARE = 0.25    # of the memory available at start: what the pages built ahead may hold by default
PROCESS_COOKIE = "FTCPROC"  # HAProxy's cookie naming the process that built a student's page
SESSION_KEPT_S = 600        # s HAProxy keeps a page's process for its websocket (twice a token's lifetime)
STARTUP_TIMEOUT = 300.0     # s for the processes to warm up (numba compiles on a first run)
HEALTH = "/static/js/bokeh.min.js"   # what HAProxy and the start-up ask a process for: a static file, no session
NO_NAME = ":="
"""The only header and cookie name copied into the session token: none can have it (a header name is a
token, a cookie's name ends at ``=``), so none is copied, where ``--exclude-*`` would need every name."""
# Neither --num-threads (one session's callbacks would run concurrently) nor --num-procs (a page and its
# websocket reach different workers): the sessions compute in app.jobs' worker pool (docs/design.md).


def _output(cmd: list[str]) -> str:
    """Standard output of ``cmd`` ("" when it is missing or fails)."""
    try:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=5, check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return ""


def _usable(text: str) -> bool:
    """Whether ``text`` is an IPv4 address other machines may reach (not loopback, not link-local)."""
    try:
        address = ipaddress.ip_address(text)
    except ValueError:
        return False
    return address.version == 4 and not (address.is_loopback or address.is_link_local)


def lan_address() -> str | None:
    """This machine's IPv4 address on the local network, or None if none is found.

    The address of the interface of the default route comes first (so not a
    container bridge), else the first global one (``ip -4 -o addr``), else
    the first of ``hostname -I``. These read the kernel's tables; nothing is
    sent on the network.
    """
    route = re.search(r"\bdev (\S+)", _output(["ip", "-4", "route", "show", "default"]))
    found = [(dev, text) for dev, text in re.findall(r"^\d+:\s+(\S+)\s+inet (\S+?)/",
                                                     _output(["ip", "-4", "-o", "addr", "show", "scope", "global"]),
                                                     re.MULTILINE) if _usable(text)]
    if found:
        return next((text for dev, text in found if route and dev == route.group(1)), found[0][1])
    return next((text for text in _output(["hostname", "-I"]).split() if _usable(text)), None)


def classroom_host() -> str:
    """The host name students type: the LAN address, else this machine's host name."""
    return lan_address() or socket.gethostname()


def classroom_args(host: str, port: int = DEFAULT_PORT, address: str = "0.0.0.0") -> list[str]:
    """Arguments of ``panel serve`` (after ``serve``) for a class reaching ``host:port``.

    Parameters
    ----------
    host : str
        Address or name in the students' URL; the websocket is accepted from
        pages loaded from ``host:port`` and ``localhost:port`` only.
    port : int
        Port to listen on.
    address : str
        Interface to bind: every one for a class, ``127.0.0.1`` in tests and benchmarks.
    """
    origins = list(dict.fromkeys([f"{host}:{port}", f"localhost:{port}"]))
    return [str(APP), "--warm", "--address", address, "--port", str(port),
            *(f"--allow-websocket-origin={origin}" for origin in origins),
            "--session-ids", "signed", *guard_args()]


def guard_args() -> list[str]:
    """Options of ``panel serve`` that keep a session to the browser that opened it: only the
    served hosts are answered and sessions are bound to a browser's cookie (:mod:`app.guard`),
    and neither cookies nor headers are copied into the session token (it is in the page)."""
    return ["--auth-module", str(GUARD), "--include-headers", NO_NAME, "--include-cookies", NO_NAME]


def classroom_env(environ: Mapping[str, str]) -> dict[str, str]:
    """``environ`` with a ``BOKEH_SECRET_KEY`` to sign session ids (a fresh random one if unset)."""
    env = dict(environ)
    if not env.get("BOKEH_SECRET_KEY"):
        env["BOKEH_SECRET_KEY"] = generate_secret_key()
    return env


def port_number(text: str) -> int:
    """``text`` as a TCP port (1-65535), for argparse."""
    try:
        port = int(text)
    except ValueError:
        port = 0
    if not 0 < port < 65536:
        raise argparse.ArgumentTypeError(f"not a port number: {text!r}")
    return port


def pool_env(environ: Mapping[str, str], port: int, size: int,
             public_port: int | None = None, budget_mb: float | None = None) -> dict[str, str]:
    """``environ`` telling the process serving on 127.0.0.1:``port`` to keep at least ``size`` pages
    built ahead, and up to what ``budget_mb`` MB hold if its students' bursts ask for more (none given: no
    limit) (read by :func:`app.classroom.arrange_pages`), asked for as from 127.0.0.1:``public_port``
    (the proxy's port, which a process behind it answers, :mod:`app.guard`; default ``port``)."""
    return {**environ, "FTC_POOL": str(size), "FTC_POOL_URL": f"http://127.0.0.1:{port}/main",
            "FTC_POOL_HOST": f"127.0.0.1:{public_port or port}",
            **({"FTC_POOL_MB": f"{budget_mb:g}"} if budget_mb is not None else {})}


def backend_args(host: str, port: int, backend_port: int) -> list[str]:
    """Arguments of ``panel serve`` for one of several processes behind the proxy: the classroom
    options for students reaching ``host:port``, listening on 127.0.0.1:``backend_port``."""
    args = classroom_args(host, port, address="127.0.0.1")
    args[args.index("--port") + 1] = str(backend_port)
    return args


def proxy_config(port: int, backends: Sequence[int], address: str = "0.0.0.0") -> str:
    """HAProxy's configuration: ``address:port`` spread over the processes on 127.0.0.1:``backends``.

    A new student goes to the process with the fewest open connections (the websockets of the
    students already in); the cookie :data:`PROCESS_COOKIE` set on the page sends its websocket,
    and the student's later pages, to the same process. A websocket goes to the process that
    built its page, whatever that cookie says: each page's response names its session
    (:data:`app.classroom.SESSION_HEADER`, removed on its way out), which HAProxy keeps with the
    process for :data:`SESSION_KEPT_S`, and finds again in the session token that the websocket
    sends (its second subprotocol, a JWT whose payload has ``session_id``). Two tabs opened at
    the same moment by a browser without the cookie may get their pages from two processes, and
    the browser keeps the cookie of the page that came last: without this, the other tab's
    websocket reached the wrong process (which made a page of its own, styled from the CDN).
    Websockets stay open for a lesson. Every process's health is checked each second (``HEAD``
    of a static file: no session is built); one that does not answer twice is left out, and its
    students' next page goes to another process (``option redispatch``), until it answers again.
    """
    from .classroom import SESSION_HEADER

    token = "req.hdr(Sec-WebSocket-Protocol,2),field(1,.),ub64dec,json_query('$.session_id')"
    sessions = "\n".join(f"    use-server p{k} if {{ var(txn.ftc_session),table_server_id(panel) eq {k} }}"
                         for k in range(1, len(backends) + 1))
    servers = "\n".join(f"    server p{k} 127.0.0.1:{p} id {k} cookie p{k} check" for k, p in enumerate(backends, 1))
    return f"""global
    maxconn 2000
defaults
    mode http
    timeout connect 5s
    timeout client 60s
    timeout server 10m
    timeout queue 10m
    timeout tunnel 4h
frontend class
    bind {address}:{port}
    default_backend panel
backend panel
    balance leastconn
    cookie {PROCESS_COOKIE} insert indirect nocache httponly
    stick-table type string len 200 size 100k expire {SESSION_KEPT_S}s
    stick store-response res.hdr({SESSION_HEADER})
    http-response del-header {SESSION_HEADER}
    http-request set-var(txn.ftc_session) {token} if {{ req.hdr_cnt(Sec-WebSocket-Protocol) gt 0 }}
{sessions}
    option redispatch
    retries 2
    option httpchk
    http-check send meth HEAD uri {HEALTH} ver HTTP/1.1 hdr Host 127.0.0.1
    http-check expect status 200
    default-server inter 1s fall 2 rise 1
{servers}
"""


def wait_ready(ports: Sequence[int], procs: Sequence[subprocess.Popen], timeout: float = STARTUP_TIMEOUT) -> None:
    """Wait until every process answers on its port (a static file: no session is built)."""
    deadline = time.monotonic() + timeout
    for port in ports:
        while True:
            for p in procs:
                if p.poll() is not None:
                    raise RuntimeError(f"{shlex.join(map(str, p.args))} exited with status {p.returncode} "
                                       f"while starting")
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}{HEALTH}", timeout=5):
                    break
            except OSError:
                if time.monotonic() > deadline:
                    raise TimeoutError(f"panel serve on port {port} did not start") from None
                time.sleep(0.5)


def free_ports(n: int) -> list[int]:
    """``n`` TCP ports nobody listens on right now on 127.0.0.1."""
    socks = [socket.socket() for _ in range(n)]
    try:
        for s in socks:
            s.bind(("127.0.0.1", 0))
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def default_pool(procs: int) -> int:
    """Pages each of ``procs`` processes keeps built ahead by default: CLASS_SIZE in all, shared."""
    return -(-CLASS_SIZE // procs)


def default_pool_memory(procs: int) -> float:
    """The memory [MB] each of ``procs`` processes' pages built ahead may hold by default:
    :data:`POOL_MEMORY_SHARE` of the memory available now, shared."""
    return POOL_MEMORY_SHARE * available_mb() / procs


def available_mb() -> float:
    """The memory [MB] available to new processes (Linux: ``MemAvailable``; elsewhere half the physical)."""
    try:
        with open("/proc/meminfo") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**21


def serve_behind_proxy(host: str, port: int, procs: int, pool: int | None = None, address: str = "0.0.0.0",
                       env: Mapping[str, str] | None = None, broker: str | None = None,
                       pool_memory: float | None = None) -> int:
    """Run ``procs`` classroom processes behind HAProxy on ``address:port``, each keeping at least ``pool``
    pages built ahead (default :func:`default_pool`) and as many as its students' largest burst, within
    ``pool_memory`` MB in all (default :func:`default_pool_memory`), sharing one lecture in Redis, until
    interrupted.

    Parameters
    ----------
    host, port, procs, pool, address, pool_memory
        As ``ftc-classroom``'s options.
    env : mapping, optional
        The processes' environment (default: this one's, with a secret to sign sessions).
    broker : str, optional
        ``redis://HOST:PORT/DB`` of a Redis to share the lecture in (``--broker``); without it a
        redis-server of our own is started on loopback, with a random password, in a temporary folder.

    Returns
    -------
    int
        0 after Ctrl-C or SIGTERM; 1 when a process keeps failing (it is named on standard error).
        A process that exits is started again meanwhile (:class:`app.supervise.Supervisor`); HAProxy
        checks every process's health and sends new students to those that answer.
    """
    from .lecture.broker import start_redis
    from .lecture.hall import BROKER_ENV
    from .supervise import Supervisor, ending_with

    pool = default_pool(procs) if pool is None else pool
    budget = default_pool_memory(procs) if pool_memory is None else pool_memory / procs
    haproxy = shutil.which("haproxy")
    if haproxy is None:
        raise SystemExit("haproxy is not installed: run tools/install-proxy.sh (as root), "
                         "or serve one process (PROCS=1)")
    env = dict(classroom_env(os.environ) if env is None else env)   # one secret: every process accepts every token
    backends = free_ports(procs)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    signal.signal(signal.SIGINT, signal.default_int_handler)   # Ctrl-C stops the class even if started ignoring it
    tmp = tempfile.mkdtemp(prefix="ftc-proxy-")
    try:
        with Supervisor() as children:
            if broker is None:
                redis = start_redis(tmp, free_ports(1)[0], preexec=ending_with(os.getpid()))
                children.adopt(f"Redis (127.0.0.1:{redis.port})", lambda: (redis.restart(), redis.process)[1],
                               redis.process)
                env[BROKER_ENV] = redis.url
            else:
                env[BROKER_ENV] = broker
            for k, b in enumerate(backends, 1):
                children.run(f"backend p{k} (127.0.0.1:{b})",
                             [sys.executable, "-m", "panel", "serve", *backend_args(host, port, b)],
                             pool_env(env, b, pool, public_port=port, budget_mb=budget))
            children.clean_up(tmp)
            wait_ready(backends, [c.process for c in children.children])
            config = Path(tmp) / "haproxy.cfg"
            config.write_text(proxy_config(port, backends, address))
            children.run("HAProxy", [haproxy, "-db", "-f", str(config)])
            print(f"Serving with:   {procs} panel processes on 127.0.0.1:{','.join(map(str, backends))} "
                  f"behind HAProxy on {address}:{port}", flush=True)
            return children.watch()
    except KeyboardInterrupt:
        print("ftc-classroom: stopped", file=sys.stderr, flush=True)
        return 0
    except (RuntimeError, TimeoutError, OSError) as failed:
        print(f"ftc-classroom: {failed}", file=sys.stderr, flush=True)
        return 1
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def count_of(option: str, least: int):
    """An argparse type: an integer of at least ``least``, for ``option``."""
    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            n = least - 1
        if n < least:
            raise argparse.ArgumentTypeError(f"{option} must be an integer of at least {least}, not {text!r}")
        return n
    return parse


def megabytes(text: str) -> float:
    """An argparse type: a number of MB, at least 0 (``--pool-memory``)."""
    try:
        mb = float(text)
    except ValueError:
        mb = -1.0
    if not 0 <= mb < float("inf"):
        raise argparse.ArgumentTypeError(f"--pool-memory must be a number of MB of at least 0, not {text!r}")
    return mb


def main(argv: Sequence[str] | None = None) -> None:
    """Print the students' URL, then serve: one ``panel serve`` in place of this process, or
    ``--procs`` of them behind HAProxy."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--port", type=port_number, default=DEFAULT_PORT)
    parser.add_argument("--procs", type=count_of("--procs", 1), default=1,
                        help="panel processes behind HAProxy (1: no proxy; a lecture hall: the machine's cores)")
    parser.add_argument("--pool", type=count_of("--pool", 0), default=None,
                        help=f"pages each process keeps built ahead at least (default: {CLASS_SIZE} in all, "
                             f"shared among the processes); more after a larger class came, within --pool-memory")
    parser.add_argument("--pool-memory", metavar="MB", type=megabytes, default=None,
                        help=f"memory the pages built ahead may hold, all processes together (default: "
                             f"{100 * POOL_MEMORY_SHARE:.0f}%% of the memory available at start)")
    parser.add_argument("--address", default="0.0.0.0", help="interface to serve on (127.0.0.1: this machine only)")
    parser.add_argument("--broker", metavar="URL", default=None,
                        help="redis://[:PASSWORD@]HOST:PORT/DB: an existing Redis that holds the lecture, shared "
                             "with other machines' processes (default: with --procs > 1, a redis-server of our own "
                             "on loopback; with one process, the lecture is kept in it)")
    launch.add_options(parser)
    args = parser.parse_args(argv)
    if args.broker is not None:
        from .lecture.broker import broker_refusal, where

        refusal = broker_refusal(args.broker)
        if refusal is not None:
            parser.error(f"--broker: {refusal}")
    lecture = launch.settings(args, parser)
    host = classroom_host() if args.address == "0.0.0.0" else args.address
    students, local = f"http://{host}:{args.port}/main", f"http://localhost:{args.port}/main"
    print(f"Students open:  {students}   (on this machine: {local})", flush=True)
    launch.announce(lecture, students, local, sys.stdout)
    env = launch.lecture_env(classroom_env(os.environ), lecture, students)
    if args.broker is not None:
        print(f"Lecture kept:   in the Redis at {where(args.broker)}", flush=True)
    elif args.procs > 1:
        print("Lecture kept:   in a Redis of our own on loopback (started and stopped with this command)", flush=True)
    if args.procs > 1:
        sys.exit(serve_behind_proxy(host, args.port, args.procs, args.pool, args.address, env, args.broker,
                                    args.pool_memory))
    if args.broker is not None:
        from .lecture.hall import BROKER_ENV

        env[BROKER_ENV] = args.broker
    cmd = [sys.executable, "-m", "panel", "serve", *classroom_args(host, args.port, address=args.address)]
    print("Serving with:   panel", shlex.join(cmd[3:]), flush=True)
    pool = default_pool(1) if args.pool is None else args.pool
    budget = default_pool_memory(1) if args.pool_memory is None else args.pool_memory
    os.execve(sys.executable, cmd, pool_env(env, args.port, pool, budget_mb=budget))


if __name__ == "__main__":
    main()
