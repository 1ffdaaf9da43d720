"""``rehab-dashboard serve``: starts, answers HTTP, stops cleanly on SIGINT and frees its port."""

from __future__ import annotations

import json
import os
import queue
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

from rehab_dashboard.dashboard.app import is_loopback

ROOT = Path(__file__).resolve().parent.parent


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _port_is_free(port: int) -> bool:
    """Whether a new server can listen on ``port`` (as servers do, with SO_REUSEADDR, so
    connections of the old one lingering in TIME_WAIT do not count)."""
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
            s.listen()
        except OSError:
            return False
        return True


class Served:
    """``rehab-dashboard serve`` in a subprocess, its output read on threads."""

    def __init__(self, *args: str, env: dict[str, str] | None = None) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "rehab_dashboard", "serve", *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            cwd=ROOT,
            env=env,
        )
        self.lines: queue.Queue[str] = queue.Queue()
        self.err: list[str] = []
        self._threads = [
            threading.Thread(target=self._read, args=(self.proc.stdout, True), daemon=True),
            threading.Thread(target=self._read, args=(self.proc.stderr, False), daemon=True),
        ]
        for t in self._threads:
            t.start()

    def _read(self, stream, out: bool) -> None:
        for line in stream:
            (self.lines.put if out else self.err.append)(line)

    def wait_for(self, text: str, timeout: float = 90.0) -> str:
        deadline = time.monotonic() + timeout
        seen = []
        while time.monotonic() < deadline:
            try:
                line = self.lines.get(timeout=0.2)
            except queue.Empty:
                if self.proc.poll() is not None:
                    break
                continue
            seen.append(line)
            if text in line:
                return line
        pytest.fail(f"{text!r} not printed; stdout {seen!r}, stderr {self.err!r}")

    def stop(self, sig: int = signal.SIGINT, timeout: float = 20.0) -> int:
        self.proc.send_signal(sig)
        return self.proc.wait(timeout)

    def kill(self) -> None:
        """Kill it if it still runs, and close its pipes."""
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(10)
        for t in self._threads:
            t.join(5.0)
        for stream in (self.proc.stdout, self.proc.stderr):
            if stream is not None:
                stream.close()


@pytest.mark.slow
def test_serve_answers_http_and_stops_on_sigint(wire_client) -> None:
    """With a client connected, SIGINT stops the server cleanly and frees the port."""
    port = _free_port()
    served = Served("--port", str(port), "--scenario", "paper-constant-force")
    try:
        line = served.wait_for("serving")
        assert "paper-constant-force" in line
        url = re.search(r"http://\S+", line).group(0)
        assert re.fullmatch(rf"http://127\.0\.0\.1:{port}/[A-Za-z0-9_-]{{32}}/", url)
        with urllib.request.urlopen(url, timeout=10) as r:
            assert r.status == 200
            assert b"<html" in r.read(4096).lower()
            assert r.headers["Set-Cookie"] is None
            assert r.headers["Referrer-Policy"] == "no-referrer"
        with pytest.raises(urllib.error.HTTPError) as refused:
            urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=10)
        with refused.value:  # an HTTPError holds the response's socket open until closed
            assert refused.value.code == 403
            assert b"access link" in refused.value.read()
        assert not _port_is_free(port)
        client = wire_client("ws" + url.removeprefix("http").removesuffix("/"))
        deadline = time.monotonic() + 30
        while client.bytes_received < 100_000 and time.monotonic() < deadline:
            time.sleep(0.1)  # the dashboard of that client is built and sent
        assert client.bytes_received >= 100_000
        assert served.stop(signal.SIGINT) == 0
        served.wait_for("stopped", timeout=5.0)
        assert _port_is_free(port), "the port is still taken after SIGINT"
        assert not any("Traceback" in e for e in served.err)
        assert not any("anyone" in e for e in served.err)
    finally:
        served.kill()


@pytest.mark.slow
def test_serve_on_all_interfaces_warns_and_stops_on_sigterm() -> None:
    port = _free_port()
    served = Served("--host", "0.0.0.0", "--port", str(port))
    try:
        served.wait_for("serving")
        assert any("anyone on that network who has the printed address" in e for e in served.err)
        assert served.stop(signal.SIGTERM) == 0
        assert _port_is_free(port)
    finally:
        served.kill()


@pytest.mark.slow
def test_serve_takes_a_token_or_none() -> None:
    """``--token`` is the one in the printed URL; ``--no-token`` warns and prints a bare URL."""
    port = _free_port()
    served = Served("--port", str(port), "--token", "class-room-7")
    try:
        line = served.wait_for("serving")
        assert line.rstrip().endswith(f"http://127.0.0.1:{port}/class-room-7/")
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/class-room-7/") as r:
            assert r.status == 200
        assert served.stop(signal.SIGINT) == 0
    finally:
        served.kill()
    port = _free_port()
    served = Served("--port", str(port), "--no-token")
    try:
        line = served.wait_for("serving")
        assert line.rstrip().endswith(f"http://127.0.0.1:{port}/")
        assert any("--no-token" in e for e in served.err)
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/") as r:
            assert r.status == 200
        assert served.stop(signal.SIGINT) == 0
    finally:
        served.kill()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--set", "controller.kp=-1"], "controller.kp"),
        (["--scenario", "no-such"], "no-such"),
        (["--port", "70000"], "--port"),
        (["--token", "a b"], "--token"),
        (["--token", "short"], "--token"),
        (["--allow-origin", "evil"], "--allow-origin"),
        (["--student-token", "student-1"], "--student-token: only with --classroom"),
        (
            ["--classroom", "--token", "same-token", "--student-token", "same-token"],
            "--student-token: the same as --token",
        ),
        (["--classroom", "--no-token"], "--no-token: not allowed with --classroom"),
        (
            ["--host", "0.0.0.0", "--no-token"],
            "--no-token: not allowed with --host 0.0.0.0; a dashboard that listens beyond",
        ),
        (["--max-iterations", "0"], "--max-iterations: 0 is out of range; allowed: [1, 1000]"),
        (
            ["--set", "session.iterations=101"],
            "session.iterations: 101 is out of range; allowed: [1, 100]",
        ),
        (
            ["--max-iterations", "5", "--set", "session.iterations=6"],
            "allowed: [1, 5]",
        ),
    ],
)
def test_serve_refuses_bad_input_in_one_line(args: list[str], message: str) -> None:
    p = subprocess.run(
        [sys.executable, "-m", "rehab_dashboard", "serve", *args],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=ROOT,
    )
    assert p.returncode == 2
    assert message in p.stderr and "Traceback" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1


def test_serve_help_names_its_options() -> None:
    p = subprocess.run(
        [sys.executable, "-m", "rehab_dashboard", "serve", "--help"],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=ROOT,
    )
    assert p.returncode == 0
    for option in ("--scenario", "--config", "--set", "--host", "--port"):
        assert option in p.stdout


def test_simulate_does_not_load_the_dashboard() -> None:
    code = (
        "import sys, io, contextlib\n"
        "from rehab_dashboard.cli import main as cli\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    cli.main(['simulate', '--json', '--set', 'session.iterations=1'])\n"
        "print(sorted(m for m in ('viser', 'plotly') if m in sys.modules))\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "[]"


def test_loopback_hosts() -> None:
    assert is_loopback("127.0.0.1") and is_loopback("localhost") and is_loopback("::1")
    assert is_loopback("127.0.0.2")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.168.1.10")
    assert not is_loopback("example.org")


def _dockerfile() -> list[tuple[str, str]]:
    """The Dockerfile's instructions as (keyword, argument), continuation lines joined."""
    text = (ROOT / "Dockerfile").read_text(encoding="utf-8").replace("\\\n", " ")
    out = []
    for line in text.splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            keyword, _, rest = line.partition(" ")
            out.append((keyword.upper(), rest.strip()))
    return out


def test_dockerfile_is_slim_non_root_and_serves_on_all_interfaces() -> None:
    steps = _dockerfile()
    assert steps[0] == ("FROM", "python:3.11-slim")
    users = [arg for kw, arg in steps if kw == "USER"]
    assert users and users[-1] not in ("root", "0")
    assert ("EXPOSE", "8080") in steps
    cmd = json.loads(next(arg for kw, arg in steps if kw == "CMD"))
    assert cmd[:2] == ["rehab-dashboard", "serve"]
    assert cmd[cmd.index("--host") + 1] == "0.0.0.0" and cmd[cmd.index("--port") + 1] == "8080"
    user_at = steps.index(("USER", users[-1]))
    installs = [i for i, (kw, arg) in enumerate(steps) if kw == "RUN" and arg.startswith("pip ")]
    assert installs and user_at > max(installs), "the install runs as root, the server as the user"


@pytest.mark.slow
def test_dockerfile_steps_install_and_start_in_a_fresh_venv(tmp_path: Path) -> None:
    """Run the Dockerfile's COPY and RUN steps in a fresh venv, then its CMD's --help.

    COPY keeps symbolic links as links, as Docker does, so the package's link to the top-level
    assets only resolves if the Dockerfile copies them too.
    """
    src = tmp_path / "src"
    src.mkdir()
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=120)
    bindir = venv / "bin"
    env = {**os.environ, "PATH": f"{bindir}{os.pathsep}{os.environ['PATH']}"}
    env.pop("VIRTUAL_ENV", None)
    ran_pip = ran_warmup = False
    for keyword, arg in _dockerfile():
        if keyword == "COPY":
            *sources, dest = arg.split()
            target = src / dest
            for name in sources:
                origin = ROOT / name
                if origin.is_dir():
                    shutil.copytree(
                        origin,
                        target,
                        symlinks=True,
                        ignore=shutil.ignore_patterns("__pycache__"),
                    )
                else:
                    shutil.copy2(origin, target if dest.endswith("/") else src / dest)
        elif keyword == "RUN" and arg.startswith("pip "):
            p = subprocess.run(
                [str(bindir / "pip"), *shlex.split(arg)[1:]],
                cwd=src,
                env=env,
                capture_output=True,
                text=True,
                timeout=1500,
            )
            assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
            ran_pip = True
        elif keyword == "RUN" and arg.startswith("rehab-dashboard "):
            p = subprocess.run(
                [str(bindir / "rehab-dashboard"), *shlex.split(arg)[1:]],
                cwd=tmp_path,
                env=env,
                capture_output=True,
                text=True,
                timeout=600,
            )
            assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
            assert "ILIC" in p.stdout  # the scenario files were installed
            ran_warmup = True
    assert ran_pip and ran_warmup
    cmd = json.loads(next(arg for kw, arg in _dockerfile() if kw == "CMD"))
    p = subprocess.run(
        [str(bindir / cmd[0]), *cmd[1:], "--help"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    assert "--host" in p.stdout
    p = subprocess.run(
        [
            str(bindir / "python"),
            "-c",
            "import viser, plotly, rehab_dashboard.dashboard.app",
        ],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr


def _environ(pid: int) -> dict[str, str]:
    raw = Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
    return dict(item.decode().split("=", 1) for item in raw if b"=" in item)


@pytest.mark.slow
@pytest.mark.parametrize("allocator", ["pymalloc", None])
def test_serve_keeps_the_allocator_it_is_given(allocator: str | None) -> None:
    """A PYTHONMALLOC the user set is kept by ``--classroom``; a plain ``serve`` sets none."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONMALLOC"}
    args = ["--port", str(_free_port()), "--token", "teacher-token-1"]
    if allocator is not None:
        env["PYTHONMALLOC"] = allocator
        args += ["--classroom", "--student-token", "student-token-2"]
    served = Served(*args, env=env)
    try:
        served.wait_for("the teacher opens" if allocator else "serving")
        assert _environ(served.proc.pid).get("PYTHONMALLOC") == allocator
        assert served.stop(signal.SIGINT) == 0
    finally:
        served.kill()


@pytest.mark.slow
def test_serve_classroom_prints_two_addresses_and_the_students_qr_code(tmp_path) -> None:
    """``--classroom``: the teacher's address and the students' (each with its own token), the
    students' as a QR code too; both open the dashboard, a third token does not."""
    port = _free_port()
    served = Served(
        "--port",
        str(port),
        "--classroom",
        "--token",
        "teacher-token-1",
        "--student-token",
        "student-token-2",
        "--store",
        str(tmp_path / "class.sqlite3"),
    )
    try:
        teacher = served.wait_for("the teacher opens")
        student = served.wait_for("students open")
        assert teacher.rstrip().endswith(f"http://127.0.0.1:{port}/teacher-token-1/")
        assert student.rstrip().endswith(f"http://127.0.0.1:{port}/student-token-2/")
        # the same process, started again on glibc's allocator (README: In the classroom)
        assert _environ(served.proc.pid).get("PYTHONMALLOC") == "malloc"
        qr = [served.lines.get(timeout=10) for _ in range(5)]
        assert all(set(line.rstrip("\n")) <= set("█▀▄ ") and len(line) > 20 for line in qr)
        for token in ("teacher-token-1", "student-token-2"):
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/{token}/", timeout=10) as r:
                assert r.status == 200 and "/t/" in r.url
        with pytest.raises(urllib.error.HTTPError) as refused:
            urllib.request.urlopen(f"http://127.0.0.1:{port}/another-token-3/", timeout=10)
        with refused.value:
            assert refused.value.code == 403
        assert served.stop(signal.SIGINT) == 0
    finally:
        served.kill()
