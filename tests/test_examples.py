"""Every numbered example has ``main()`` and a ``__main__`` guard, runs and prints something.

The dashboard example is started for real: its URL must answer with the dashboard's page, and
Ctrl+C (SIGINT) must stop it cleanly.
"""

from __future__ import annotations

import ast
import re
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).parent.parent / "examples").glob("[0-9][0-9]_*.py"))
SERVING = {"06_dashboard.py"}
"""Examples that serve until stopped, smoke-tested by starting and stopping them."""


def test_there_are_examples():
    assert len(EXAMPLES) >= 6
    assert SERVING <= {p.name for p in EXAMPLES}


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_has_main_and_a_guard(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    assert any(isinstance(n, ast.FunctionDef) and n.name == "main" for n in tree.body)
    guards = [
        n
        for n in tree.body
        if isinstance(n, ast.If) and ast.unparse(n.test) == "__name__ == '__main__'"
    ]
    assert len(guards) == 1 and "main()" in ast.unparse(guards[0])
    # nothing runs on import: only the docstring, imports, definitions and the guard
    body = tree.body[1:] if ast.get_docstring(tree) else tree.body
    loose = [
        n.lineno for n in body if not isinstance(n, ast.Import | ast.ImportFrom | ast.FunctionDef)
    ]
    assert loose == [guards[0].lineno], f"{path.name}: code outside main() at lines {loose}"


@pytest.mark.parametrize(
    "path", [p for p in EXAMPLES if p.name not in SERVING], ids=lambda p: p.name
)
def test_example_runs(path):
    text = path.read_text(encoding="utf-8")
    assert text.startswith('"""' + path.name[:2] + " · ")  # a numbered docstring title
    p = subprocess.run([sys.executable, str(path)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert len(p.stdout.splitlines()) >= 4


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_the_dashboard_example_serves_and_stops():
    path = next(p for p in EXAMPLES if p.name == "06_dashboard.py")
    cmd = [sys.executable, str(path), "--port", str(_free_port())]
    with subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # as from a terminal
    ) as proc:  # the pipes are closed however the test ends
        out, err = _serve_and_stop(proc)
    assert proc.returncode == 0, err
    assert "stopped" in out and "Traceback" not in err


def _serve_and_stop(proc: subprocess.Popen[str]) -> tuple[str, str]:
    try:
        assert proc.stdout is not None
        lines = []
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            assert line, f"the example stopped: {proc.stderr.read() if proc.stderr else ''}"
            lines.append(line)
            if line.startswith("dashboard at "):
                break
        url = lines[-1].removeprefix("dashboard at ").strip()
        assert re.fullmatch(r"http://127\.0\.0\.1:[0-9]+/[A-Za-z0-9_-]{32}/", url), url
        with urllib.request.urlopen(url, timeout=30) as page:
            assert page.status == 200
            assert b"<html" in page.read().lower()
        proc.send_signal(signal.SIGINT)
        return proc.communicate(timeout=180)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
