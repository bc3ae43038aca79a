"""``make classroom`` (app/serve.py): the ``panel serve`` options, the LAN address, the secret.

Headless: the options are parsed by the installed Panel's own ``serve``
parser, so a renamed or removed option fails here, and HAProxy's configuration by
the installed HAProxy (``haproxy -c``; skipped where it is not installed). The running server is
tested in ``tests/browser/test_classroom_server.py``.
"""
from __future__ import annotations

import argparse
import ipaddress
import shutil
import subprocess

import pytest
from bokeh.util.token import check_session_id_signature, generate_session_id
from panel.command.serve import Serve
from tornado.httputil import HTTPHeaders, HTTPInputError, parse_cookie

from app import serve
from app.classroom import SESSION_HEADER
from app.lecture import hall

IP_ADDR = ("3: docker0    inet 172.17.0.1/16 brd 172.17.255.255 scope global docker0\\       valid_lft forever\n"
           "4: virbr0    inet 169.254.3.1/16 scope global virbr0\\       valid_lft forever\n"
           "5: wlan0    inet 10.1.2.3/24 brd 10.1.2.255 scope global dynamic wlan0\\       valid_lft 3000sec\n")
IP_ROUTE = "default via 10.1.2.1 dev wlan0 proto dhcp src 10.1.2.3 metric 600\n"


def parse_serve(args: list[str]) -> argparse.Namespace:
    """``args`` as ``panel serve`` of the installed Panel reads them."""
    parser = argparse.ArgumentParser()
    Serve(parser)
    return parser.parse_args(args)


def fake_run(outputs: dict[str, str]):
    """A ``subprocess.run`` answering a command from ``outputs[start of the command line]``;
    other commands are not installed."""
    def run(cmd, **_kwargs):
        line = " ".join(cmd)
        for start, out in outputs.items():
            if line.startswith(start):
                return subprocess.CompletedProcess(cmd, 0, stdout=out, stderr="")
        raise FileNotFoundError(cmd[0])
    return run


def test_classroom_options():
    ns = parse_serve(serve.classroom_args("10.1.2.3", 8080))
    assert ns.files == [str(serve.APP)]
    assert ns.address == "0.0.0.0" and ns.port == 8080
    assert ns.allow_websocket_origin == ["10.1.2.3:8080", "localhost:8080"]
    assert ns.warm
    assert ns.session_ids == "signed"
    assert ns.include_headers == [serve.NO_NAME] and ns.include_cookies == [serve.NO_NAME]
    assert not ns.num_threads                     # the sessions compute in app.jobs' worker pool
    assert ns.num_procs == 1                      # one process: a page and its websocket meet one session


def test_local_bind_for_tests_and_benchmarks():
    ns = parse_serve(serve.classroom_args("127.0.0.1", 5007, address="127.0.0.1"))
    assert ns.address == "127.0.0.1"
    assert ns.allow_websocket_origin == ["127.0.0.1:5007", "localhost:5007"]
    assert parse_serve(serve.classroom_args("localhost", 5007)).allow_websocket_origin == ["localhost:5007"]


def test_no_header_or_cookie_can_have_the_included_name():
    cookies = parse_cookie(f"a=1; {serve.NO_NAME}=2; :=; =:=; {serve.NO_NAME}")
    assert cookies and serve.NO_NAME not in cookies
    with pytest.raises(HTTPInputError):          # tornado refuses such a request
        HTTPHeaders.parse(f"Host: x\r\n{serve.NO_NAME}: 1\r\n")


def test_lan_address_of_the_default_route(monkeypatch):
    monkeypatch.setattr(serve.subprocess, "run", fake_run({"ip -4 -o addr": IP_ADDR, "ip -4 route": IP_ROUTE,
                                                           "hostname": "10.9.9.9\n"}))
    assert serve.lan_address() == "10.1.2.3"        # not the container bridge listed first


def test_lan_address_without_a_default_route(monkeypatch):
    monkeypatch.setattr(serve.subprocess, "run", fake_run({"ip -4 -o addr": IP_ADDR, "ip -4 route": ""}))
    assert serve.lan_address() == "172.17.0.1"      # the first global one; link-local skipped


def test_lan_address_falls_back_to_hostname_i(monkeypatch):
    monkeypatch.setattr(serve.subprocess, "run", fake_run({"hostname -I": "fd00::2 169.254.1.1 10.9.9.9 \n"}))
    assert serve.lan_address() == "10.9.9.9"


def test_classroom_host_falls_back_to_the_host_name(monkeypatch):
    monkeypatch.setattr(serve.subprocess, "run", fake_run({"hostname -I": "127.0.1.1\n"}))
    monkeypatch.setattr(serve.socket, "gethostname", lambda: "teacher-pc")
    assert serve.lan_address() is None
    assert serve.classroom_host() == "teacher-pc"


def test_lan_address_on_this_machine():
    address = serve.lan_address()
    assert address is None or not ipaddress.ip_address(address).is_loopback


def test_secret_generated_unless_given():
    env = serve.classroom_env({"PATH": "/bin"})
    key = env["BOKEH_SECRET_KEY"]
    assert len(key) >= 32 and env["PATH"] == "/bin"
    assert serve.classroom_env({})["BOKEH_SECRET_KEY"] != key          # fresh for every start
    assert serve.classroom_env({"BOKEH_SECRET_KEY": "kept" * 10})["BOKEH_SECRET_KEY"] == "kept" * 10
    session_id = generate_session_id(secret_key=key.encode(), signed=True)
    assert check_session_id_signature(session_id, secret_key=key.encode(), signed=True)


def test_main_prints_the_url_and_execs_panel_serve(monkeypatch, capsys):
    calls = []
    monkeypatch.setattr(serve, "classroom_host", lambda: "10.1.2.3")
    monkeypatch.setattr(serve.os, "execve", lambda exe, argv, env: calls.append((exe, argv, env)))
    monkeypatch.delenv("BOKEH_SECRET_KEY", raising=False)
    serve.main(["--port", "5010"])
    assert "http://10.1.2.3:5010/main" in capsys.readouterr().out
    (exe, argv, env), = calls
    assert argv[1:4] == ["-m", "panel", "serve"]
    assert argv[4:] == serve.classroom_args("10.1.2.3", 5010)
    assert env["BOKEH_SECRET_KEY"]


@pytest.mark.parametrize("bad", ["0", "-1", "x"])
def test_main_rejects_a_bad_port(bad, monkeypatch):
    monkeypatch.setattr(serve.os, "execve", lambda *a: pytest.fail("served"))
    with pytest.raises(SystemExit):
        serve.main(["--port", bad])


# -- several processes behind HAProxy (make classroom PROCS=N) --------------------------------------

def test_backend_listens_on_loopback_and_accepts_the_students_origin():
    ns = parse_serve(serve.backend_args("10.1.2.3", 5006, 40001))
    assert ns.address == "127.0.0.1" and ns.port == 40001
    assert ns.allow_websocket_origin == ["10.1.2.3:5006", "localhost:5006"]   # pages come through the proxy
    assert ns.session_ids == "signed" and ns.warm


def test_proxy_config_sends_a_page_and_its_websocket_to_one_process():
    config = serve.proxy_config(5006, [40001, 40002])
    assert "bind 0.0.0.0:5006" in config
    assert f"cookie {serve.PROCESS_COOKIE} insert indirect nocache" in config
    servers = [line.split() for line in config.splitlines() if line.strip().startswith("server ")]
    assert servers == [["server", "p1", "127.0.0.1:40001", "id", "1", "cookie", "p1", "check"],
                       ["server", "p2", "127.0.0.1:40002", "id", "2", "cookie", "p2", "check"]]
    assert "balance leastconn" in config and "timeout tunnel" in config
    # a websocket goes to the process that built its page (named by the page's session id), whatever the cookie says
    assert f"stick store-response res.hdr({SESSION_HEADER})" in config and f"expire {serve.SESSION_KEPT_S}s" in config
    assert "use-server p2 if { var(txn.ftc_session),table_server_id(panel) eq 2 }" in config
    assert f"http-check send meth HEAD uri {serve.HEALTH} " in config and "option redispatch" in config


def test_haproxy_accepts_the_config(tmp_path):
    haproxy = shutil.which("haproxy")
    if haproxy is None:
        pytest.skip("haproxy is not installed (tools/install-proxy.sh installs it as root)")
    cfg = tmp_path / "haproxy.cfg"
    cfg.write_text(serve.proxy_config(5006, [40001, 40002], "127.0.0.1"))
    check = subprocess.run([haproxy, "-c", "-f", str(cfg)], capture_output=True, text=True, timeout=30)
    assert check.returncode == 0, check.stdout + check.stderr


def test_pool_env_is_read_by_the_serving_process(monkeypatch):
    from app import memory
    from app.classroom import arrange_pages
    from app.jobs import WORKERS

    env = serve.pool_env({"PATH": "/bin"}, 40001, 4, budget_mb=120)
    assert env["PATH"] == "/bin" and env["FTC_POOL"] == "4" and env["FTC_POOL_MB"] == "120"
    assert env["FTC_POOL_URL"] == "http://127.0.0.1:40001/main"
    assert "FTC_POOL_MB" not in serve.pool_env({}, 40001, 4)              # no budget given: none
    calls = []
    monkeypatch.setattr("app.classroom.order.serve_pages_in_order", lambda **kw: calls.append(kw))
    arrange_pages(env)
    arrange_pages({})
    quiet = WORKERS.quiet_for                              # built ahead while the students' updates are quiet
    frozen = memory.keep_long_lived                         # and frozen once built
    assert calls == [{"pool": 4, "url": "http://127.0.0.1:40001/main", "host": "127.0.0.1:40001",
                      "updates_quiet": quiet, "after_build": frozen, "budget_mb": 120.0},
                     {"pool": 0, "url": "", "host": "", "updates_quiet": quiet, "after_build": frozen,
                      "budget_mb": float("inf")}]


def test_main_with_procs_serves_behind_the_proxy(monkeypatch, capsys):
    calls = []
    monkeypatch.setattr(serve, "serve_behind_proxy", lambda *a: calls.append(a) or 0)
    monkeypatch.setattr(serve.os, "execve", lambda *a: pytest.fail("exec'd one process"))
    with pytest.raises(SystemExit) as done:
        serve.main(["--port", "5010", "--procs", "2", "--pool", "1", "--address", "127.0.0.1"])
    assert done.value.code == 0
    (call,) = calls
    assert call[:5] == ("127.0.0.1", 5010, 2, 1, "127.0.0.1") and call[6] is None    # no --broker: one of ours
    assert call[7] is None                                                  # no --pool-memory: the default
    assert call[5][hall.KEY_ENV] and call[5][hall.STUDENTS_ENV] == "http://127.0.0.1:5010/main"  # a lecture
    out = capsys.readouterr().out
    assert "http://127.0.0.1:5010/main" in out and "Lecturer:" in out and "a Redis of our own" in out


def test_one_process_keeps_a_pool(monkeypatch):
    calls = []
    monkeypatch.setattr(serve, "classroom_host", lambda: "10.1.2.3")
    monkeypatch.setattr(serve.os, "execve", lambda exe, argv, env: calls.append(env))
    serve.main(["--port", "5010", "--pool", "2"])
    serve.main(["--port", "5010", "--pool-memory", "240"])
    env, budgeted = calls
    assert env["FTC_POOL"] == "2" and env["FTC_POOL_URL"] == "http://127.0.0.1:5010/main"
    assert float(env["FTC_POOL_MB"]) == pytest.approx(serve.default_pool_memory(1), rel=0.2)   # a share of what is free
    assert budgeted["FTC_POOL_MB"] == "240"


def test_by_default_the_processes_keep_a_class_of_30_built_ahead_between_them(monkeypatch):
    envs, behind = [], []
    monkeypatch.setattr(serve, "classroom_host", lambda: "10.1.2.3")
    monkeypatch.setattr(serve.os, "execve", lambda exe, argv, env: envs.append(env))
    monkeypatch.setattr(serve, "serve_behind_proxy", lambda *a: behind.append(a) or 0)
    serve.main(["--port", "5010"])
    for procs in (2, 4, 7):
        with pytest.raises(SystemExit):
            serve.main(["--port", "5010", "--procs", str(procs)])
    assert envs[0]["FTC_POOL"] == "30"
    assert [a[2:4] for a in behind] == [(2, None), (4, None), (7, None)]
    assert [serve.default_pool(n) for n in (1, 2, 4, 7, 30, 31)] == [30, 15, 8, 5, 1, 1]


def test_the_processes_behind_the_proxy_share_the_default_pool(monkeypatch):
    sizes = []

    class Stop(Exception):
        pass

    def pool_env(env, port, size, public_port, budget_mb):
        sizes.append((size, budget_mb))
        raise Stop
    monkeypatch.setattr(serve.shutil, "which", lambda name: "/usr/sbin/haproxy")
    monkeypatch.setattr(serve, "pool_env", pool_env)
    monkeypatch.setattr(serve.signal, "signal", lambda *a: None)       # the test process keeps its handlers
    monkeypatch.setattr(serve, "available_mb", lambda: 4000.0)
    for procs, pool, memory in ((2, None, None), (3, None, None), (2, 4, 600.0)):
        with pytest.raises(Stop):
            serve.serve_behind_proxy("127.0.0.1", 5010, procs, pool, broker="redis://127.0.0.1:1/0",
                                     pool_memory=memory)
    # a quarter of the memory available, or --pool-memory, shared as the pool is
    assert sizes == [(15, 500.0), (10, pytest.approx(1000 / 3)), (4, 300.0)]


@pytest.mark.parametrize("bad", [["--procs", "0"], ["--procs", "x"], ["--pool", "-1"], ["--pool-memory", "-5"],
                                 ["--pool-memory", "lots"], ["--pool-memory", "inf"]])
def test_main_rejects_bad_counts(bad, monkeypatch, capsys):
    monkeypatch.setattr(serve.os, "execve", lambda *a: pytest.fail("served"))
    with pytest.raises(SystemExit):
        serve.main(bad)
    assert bad[0] in capsys.readouterr().err


def test_serve_behind_proxy_without_haproxy_says_how_to_install(monkeypatch):
    monkeypatch.setattr(serve.shutil, "which", lambda name: None)
    with pytest.raises(SystemExit, match="tools/install-proxy.sh"):
        serve.serve_behind_proxy("127.0.0.1", 5010, 2)
