"""``make classroom`` (app/serve.py): the ``panel serve`` options, the LAN address, the secret.

Headless: the options are parsed by the installed Panel's own ``serve``
parser, so a renamed or removed option fails here. The running server is
tested in ``tests/browser/test_classroom_server.py``.
"""
from __future__ import annotations

import argparse
import subprocess

import pytest
from bokeh.util.token import check_session_id_signature, generate_session_id
from panel.command.serve import Serve
from tornado.httputil import HTTPHeaders, HTTPInputError, parse_cookie

from app import serve

IP_OUTPUT = ("1: lo    inet 127.0.0.1/8 scope host lo\\       valid_lft forever preferred_lft forever\n"
             "2: docker0    inet 169.254.3.1/16 scope link docker0\\       valid_lft forever\n"
             "3: wlan0    inet 10.1.2.3/24 brd 10.1.2.255 scope global dynamic wlan0\\       valid_lft 3000sec\n")


def parse_serve(args: list[str]) -> argparse.Namespace:
    """``args`` as ``panel serve`` of the installed Panel reads them."""
    parser = argparse.ArgumentParser()
    Serve(parser)
    return parser.parse_args(args)


def fake_run(outputs: dict[str, str | None]):
    """A ``subprocess.run`` answering each command name from ``outputs`` (None: not installed)."""
    def run(cmd, **_kwargs):
        out = outputs.get(cmd[0])
        if out is None:
            raise FileNotFoundError(cmd[0])
        return subprocess.CompletedProcess(cmd, 0, stdout=out, stderr="")
    return run


def test_classroom_options():
    ns = parse_serve(serve.classroom_args("10.1.2.3", 8080))
    assert ns.files == [str(serve.APP)]
    assert ns.address == "0.0.0.0" and ns.port == 8080
    assert ns.allow_websocket_origin == ["10.1.2.3:8080", "localhost:8080"]
    assert ns.warm
    assert ns.session_ids == "signed"
    assert ns.include_headers == [serve.NO_NAME] and ns.include_cookies == [serve.NO_NAME]
    assert ns.num_threads == serve.NUM_THREADS >= 2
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


def test_lan_address_from_ip(monkeypatch):
    monkeypatch.setattr(serve.subprocess, "run", fake_run({"ip": IP_OUTPUT, "hostname": "10.9.9.9\n"}))
    assert serve.lan_address() == "10.1.2.3"        # not loopback, not link-local


def test_lan_address_falls_back_to_hostname_i(monkeypatch):
    monkeypatch.setattr(serve.subprocess, "run", fake_run({"ip": None, "hostname": "fd00::2 10.9.9.9 \n"}))
    assert serve.lan_address() == "10.9.9.9"


def test_classroom_host_falls_back_to_the_host_name(monkeypatch):
    monkeypatch.setattr(serve.subprocess, "run", fake_run({"ip": "1: lo    inet 127.0.0.1/8 scope host lo\n",
                                                           "hostname": None}))
    monkeypatch.setattr(serve.socket, "gethostname", lambda: "teacher-pc")
    assert serve.lan_address() is None
    assert serve.classroom_host() == "teacher-pc"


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
