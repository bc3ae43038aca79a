"""``ftc-dashboard`` (app/cli.py): the options ``make dashboard`` passes reach ``panel serve`` unchanged."""
from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

from app import cli
from app.serve import APP, guard_args

ROOT = Path(__file__).resolve().parents[1]


def served(monkeypatch, argv: list[str]) -> list[str]:
    """The ``panel serve`` command line ``ftc-dashboard argv`` would replace itself by."""
    calls = []
    monkeypatch.setattr(cli.os, "execv", lambda path, cmd: calls.append(cmd))
    cli.main(argv)
    (cmd,) = calls
    assert cmd[:4] == [sys.executable, "-m", "panel", "serve"]
    return cmd[4:]


def test_defaults_are_this_machine_only(monkeypatch):
    assert served(monkeypatch, []) == [str(APP), "--warm", "--port", "5006", "--address", "localhost",
                                       "--allow-websocket-origin=localhost:5006", *guard_args()]


def test_the_makefile_options_and_unknown_ones_are_passed_on(monkeypatch):
    target = re.search(r"^dashboard:.*\n\t(.*)$", (ROOT / "Makefile").read_text(), flags=re.M)[1]
    assert target.startswith("$(BIN)/ftc-dashboard ")
    args = served(monkeypatch, ["--port", "8080", "--address", "127.0.0.1",
                                "--allow-websocket-origin=lab:8080", "--num-threads", "2"])
    assert args == [str(APP), "--warm", "--port", "8080", "--address", "127.0.0.1",
                    "--allow-websocket-origin=lab:8080", *guard_args(), "--num-threads", "2"]


def test_a_bad_port_is_refused_by_name(capsys):
    with pytest.raises(SystemExit):
        cli.main(["--port", "70000"])
    assert "--port" in capsys.readouterr().err
