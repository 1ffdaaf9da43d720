"""The core's one compiler setting (``core/jit``): what it compiles is kept in numba's cache, and
``compiled_here`` tells a process that compiled from one that loaded (``serve`` says which)."""

from __future__ import annotations

import importlib
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from rehab_dashboard.core.jit import compiled_here

MODULE = textwrap.dedent(
    """
    from rehab_dashboard.core.jit import njit


    @njit()
    def twice(x: float) -> float:
        return 2.0 * x
    """
)


def test_compiled_here_counts_what_this_process_compiled_not_what_it_loaded(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "jit_probe.py").write_text(MODULE, encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))
    probe = importlib.import_module("jit_probe")
    before = compiled_here()
    assert probe.twice(1.5) == 3.0
    assert compiled_here() == before + 1  # compiled now: the cache was empty
    assert probe.twice(2.5) == 5.0
    assert compiled_here() == before + 1  # the same machine code again
    assert probe.twice(2) == 4.0
    assert compiled_here() == before + 2  # another argument type, another machine code
    loaded = subprocess.run(
        [sys.executable, "-c", "import jit_probe; from rehab_dashboard.core.jit import "
         "compiled_here; jit_probe.twice(1.5); print(compiled_here())"],
        cwd=tmp_path, capture_output=True, text=True, check=True,
    )  # fmt: skip
    assert loaded.stdout.strip() == "0"  # a fresh process finds it in numba's cache
