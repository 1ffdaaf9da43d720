"""The README's shell blocks run as written, after the quick start.

The quick start's blocks (those that install) are the set-up: here the venv is the one running the
tests, reached as ``.venv/bin/`` from a scratch folder that links the source tree's ``examples``
and ``assets``, with the package under test first on PYTHONPATH and the session library in a
temporary file. Every other ``sh`` block runs in one bash script, in order, with ``set -e``.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


def shell_blocks() -> list[str]:
    """The ``sh`` blocks of the README, in order, without those of the quick start."""
    blocks = re.findall(r"^```sh\n(.*?)^```", README.read_text(encoding="utf-8"), re.M | re.S)
    return [b for b in blocks if "pip install" not in b]


def test_readme_commands_have_no_placeholders() -> None:
    for block in shell_blocks():
        for line in block.splitlines():
            command = line.split("  #")[0]
            assert not re.search(r"\[--|\[[A-Z]+\]| \| |\.\.\.", command), line
            assert command.startswith(".venv/bin/") or command.startswith("out="), line


@pytest.mark.slow
def test_readme_shell_blocks_run(tmp_path: Path) -> None:
    blocks = shell_blocks()
    assert len(blocks) >= 4
    work = tmp_path / "src"
    (work / ".venv").mkdir(parents=True)
    (work / ".venv" / "bin").symlink_to(Path(sys.executable).parent)
    for name in ("examples", "assets", "tests"):  # tests/data: the README reads its .fis files
        (work / name).symlink_to(ROOT / name)
    script = "set -euo pipefail\n" + "\n".join(blocks)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env["REHAB_DASHBOARD_STORE"] = str(tmp_path / "library.sqlite3")
    env["TMPDIR"] = str(tmp_path)
    p = subprocess.run(
        ["bash", "-c", script], cwd=work, env=env, capture_output=True, text=True, timeout=900
    )
    assert p.returncode == 0, p.stderr[-3000:]
    assert "Traceback" not in p.stderr
    out = p.stdout
    assert "ILIC (recommended law)" in out and "SPARC" in out
    assert "robot.urdf" in out and "arm.urdf" in out
    assert "recommended target for the next repetition" in out
    outputs = [d for d in tmp_path.iterdir() if d.is_dir() and d.name.startswith("tmp")]
    written = {f.name for d in outputs for f in d.rglob("*")}
    assert {"monday.json", "cmp.html", "monday.html", "rules.fis", "clinic.html"} <= written
    assert not any(ROOT.joinpath(name).exists() for name in ("monday.json", "cmp.html"))
