"""app/lecture/launch.py: ftc-classroom's lecture options, its Lecturer: line and QR code, the
settings handed to the serving process, and a bad lesson, key or folder refused at start."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from app import serve
from app.lecture import hall
from app.lecture.roles import KEY_PATTERN
from test_lecture_qr import decoded, text_modules

ROOT = Path(__file__).resolve().parents[1]
LESSON = ROOT / "lessons" / "lecturers-guide.toml"
STUDENTS = "http://127.0.0.1:5111/main"


@pytest.fixture(autouse=True)
def elsewhere(monkeypatch, tmp_path):
    """Each test in a folder of its own (the default lecture folder is made in the current one)."""
    monkeypatch.chdir(tmp_path)


def started(monkeypatch, capsys, *args: str, env: dict[str, str] | None = None) -> tuple[list[str], dict, str]:
    """What ``ftc-classroom --address 127.0.0.1 --port 5111 *args`` prints and would run (the command
    and environment of ``panel serve``), without running it."""
    monkeypatch.delenv(hall.KEY_ENV, raising=False)
    for name, value in (env or {}).items():
        monkeypatch.setenv(name, value)
    ran = []
    monkeypatch.setattr(serve.os, "execve", lambda path, cmd, environ: ran.append((cmd, environ)))
    serve.main(["--address", "127.0.0.1", "--port", "5111", *args])
    (cmd, environ), = ran
    return cmd, environ, capsys.readouterr().out


def test_the_lecturers_line_follows_the_students_and_the_settings_reach_the_server(monkeypatch, capsys, tmp_path):
    cmd, env, out = started(monkeypatch, capsys, "--lesson", str(LESSON), "--lecture-dir", str(tmp_path / "polls"))
    lines = out.splitlines()
    assert lines[0].startswith(f"Students open:  {STUDENTS}")
    assert lines[1].startswith("Lecturer:       ")
    key = env[hall.KEY_ENV]
    assert KEY_PATTERN.match(key) and len(key) == 43                    # secrets.token_urlsafe(32)
    assert lines[1].split()[1] == f"{STUDENTS}?lecturer={key}"
    assert f"http://localhost:5111/main?lecturer={key}" in lines[1]
    assert env[hall.LESSON_ENV] == str(LESSON) and env[hall.FOLDER_ENV] == str(tmp_path / "polls")
    assert env[hall.STUDENTS_ENV] == STUDENTS and (tmp_path / "polls").is_dir()
    assert "Lesson:         Flatness-based FTC: the lecturer's guide's exercises (12 steps)" in out
    code = out.split(f"Students can scan {STUDENTS}:\n")[1].split("Serving with:")[0]
    assert decoded(text_modules(code)) == [STUDENTS]
    assert cmd[1:4] == ["-m", "panel", "serve"] and key not in " ".join(cmd)   # not in the process list


def test_a_new_key_each_start_unless_given(monkeypatch, capsys):
    keys = {started(monkeypatch, capsys)[1][hall.KEY_ENV] for _ in range(2)}
    assert len(keys) == 2
    given = "the-lecturers-own-key"
    assert started(monkeypatch, capsys, "--lecturer-key", given)[1][hall.KEY_ENV] == given
    assert started(monkeypatch, capsys, env={hall.KEY_ENV: given})[1][hall.KEY_ENV] == given
    assert started(monkeypatch, capsys, "--lecturer-key", "mine-on-the-command-line",
                   env={hall.KEY_ENV: given})[1][hall.KEY_ENV] == "mine-on-the-command-line"


def test_no_lesson_and_the_default_folder(monkeypatch, capsys, tmp_path):
    _, env, out = started(monkeypatch, capsys, env={hall.LESSON_ENV: "/stale/lesson.toml"})
    assert hall.LESSON_ENV not in env and "Lesson:" not in out
    assert env[hall.FOLDER_ENV] == str(tmp_path / "lectures") and f"Polls go to:    {tmp_path / 'lectures'}" in out


@pytest.mark.parametrize("args, env, words", [
    (["--lecturer-key", "short"], {}, ["--lecturer-key", "12 to 128 characters"]),
    ([], {hall.KEY_ENV: "has spaces in it"}, [hall.KEY_ENV, "12 to 128 characters"]),
    (["--procs", "2", "--broker", "http://127.0.0.1:6379/0"], {}, ["--broker", "not a Redis URL"]),
    (["--broker", "redis://:secret-pw@127.0.0.1:1/0"], {}, ["--broker", "127.0.0.1:1/0 does not answer"]),
])
def test_bad_settings_are_refused_at_start(monkeypatch, capsys, args, env, words):
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    with pytest.raises(SystemExit) as stopped:
        serve.main(["--address", "127.0.0.1", *args])
    err = capsys.readouterr().err
    assert stopped.value.code == 2 and all(w in err for w in words), err


def test_a_folder_that_cannot_be_made_is_refused(monkeypatch, capsys, tmp_path):
    (tmp_path / "file").write_text("")
    with pytest.raises(SystemExit):
        serve.main(["--address", "127.0.0.1", "--lecture-dir", str(tmp_path / "file" / "polls")])
    assert "--lecture-dir" in capsys.readouterr().err


def classroom(*args: str) -> subprocess.CompletedProcess:
    """``ftc-classroom *args`` as installed, in a process of its own (it ends by itself: these fail at start)."""
    script = Path(sys.executable).parent / "ftc-classroom"
    return subprocess.run([str(script), *args], capture_output=True, text=True, timeout=120, cwd=ROOT,
                          env={k: v for k, v in os.environ.items() if k != hall.KEY_ENV})


def test_ftc_classroom_help_lists_the_lecture_options():
    done = classroom("--help")
    assert done.returncode == 0
    assert all(w in done.stdout for w in ("--lecturer-key KEY", hall.KEY_ENV, "--lesson FILE", "--lecture-dir DIR"))
    assert "--pool-memory MB" in done.stdout and "25% of the memory available" in done.stdout


def test_ftc_classroom_refuses_a_bad_lesson_naming_the_step_and_the_field(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('title = "L"\n[[steps]]\ntitle = "one"\n[[steps]]\ntitle = "two"\nquestion = "who"\n')
    done = classroom("--address", "127.0.0.1", "--port", "5112", "--lesson", str(bad))
    assert done.returncode == 2 and "Students open" not in done.stdout
    assert "--lesson:" in done.stderr and "step 2: question must be one of" in done.stderr, done.stderr


def test_a_broker_that_does_not_answer_is_named_without_its_password(monkeypatch, capsys):
    with pytest.raises(SystemExit) as stopped:
        serve.main(["--address", "127.0.0.1", "--procs", "2", "--broker", "redis://:the-broker-password@127.0.0.1:1/3"])
    err = capsys.readouterr().err
    assert stopped.value.code == 2 and "redis://127.0.0.1:1/3 does not answer" in err and "the-broker-password" not in err
