"""What the fuzz tests (``tests/test_fuzz_*.py``) share: profiles, value strategies, the property.

Profiles: ``ci`` (the default; a bounded number of examples per test) and ``long`` (10,000 per
test), chosen with ``HYPOTHESIS_PROFILE=long``. The property of every case: the command line
exits 0 or 2 (never 1, an internal error), and a refusal leaves the library file as it was, byte
for byte. Each case has hypothesis's ``deadline`` of 5 s.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from rehab_dashboard.cli.main import main

settings.register_profile(
    "ci",
    max_examples=40,
    deadline=5000,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    database=None,
)
settings.register_profile(
    "long",
    max_examples=10_000,
    deadline=5000,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    database=None,
)
PROFILE = settings.get_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
"""The settings every fuzz test runs with."""

SPECIAL_NUMBERS = [
    0,
    -0.0,
    5e-324,
    -5e-324,
    2.2250738585072014e-308,
    1e-300,
    1e-12,
    1e-6,
    1e300,
    1.7976931348623157e308,
    10**20,
    2**63,
    10**400,
    -(10**400),
    10**4000,
]

HOSTILE_TEXTS = [
    "9" * 5000,
    "-" + "9" * 5000,
    "9" * 4301,
    "1" + "0" * 400,
    "1e99999",
    "a\x00b",
    "\x00",
    "x\x1b]0;title\x07",
    "\u202e",
    "/dev/zero",
    "/dev/urandom",
    "/proc/self/environ",
    "x" * 5000,
]
"""Texts that once reached an internal error or a hang somewhere: over-long whole numbers (Python
refuses to convert more than 4,300 digits), NUL bytes (no system call takes them), terminal
escapes, endless devices."""

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(),
    st.integers(min_value=-(10**600), max_value=10**600),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-1e4, max_value=1e4),
    st.sampled_from(SPECIAL_NUMBERS),
    st.text(max_size=30),
    st.sampled_from(["12", "nan", "inf", "none", "true", "", " ", "1e400", "NB", "\x00", "0x10"]),
    st.text(min_size=200, max_size=2000),
    st.sampled_from(HOSTILE_TEXTS),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=6), st.dictionaries(st.text(max_size=8), inner, max_size=3)
    ),
    max_leaves=12,
)
"""Any value a file may hold where a config value belongs."""


def deep(depth: int) -> Any:
    """A list nested ``depth`` deep."""
    out: list[Any] = []
    for _ in range(depth):
        out = [out]
    return out


def run_cli(args: list[str]) -> tuple[int, str]:
    """``rehab_dashboard.cli.main.main(args)`` in this process: exit code and stderr."""
    err = io.StringIO()
    out = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            code = main(args)
        except SystemExit as exc:  # argparse's own refusals
            code = int(exc.code or 0)
    return code, err.getvalue()


def library_bytes(path: Path) -> dict[str, bytes]:
    """The library file and its write-ahead log, as bytes (what a refusal must leave alone)."""
    out = {}
    for suffix in ("", "-wal"):
        p = Path(str(path) + suffix)
        if p.exists():
            out[suffix] = p.read_bytes()
    return out


def check_outcome(code: int, err: str) -> None:
    """The property: a result (0) or a one-line refusal (2); never an internal error."""
    assert code in (0, 2), (code, err[-2000:])
    assert "Traceback" not in err and "internal error" not in err, err[-2000:]
    if code == 2:
        last = err.strip().splitlines()[-1] if err.strip() else ""
        assert last, "a refusal says why"
        assert len(last) < 1000, last[:300]


def toml_value(v: Any) -> str | None:
    """``v`` in TOML, or None where TOML cannot write it (null, big integers, mixed tables)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v) if abs(v) < 10**4000 else None
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        parts = [toml_value(x) for x in v]
        return None if any(p is None for p in parts) else "[" + ", ".join(parts) + "]"  # type: ignore[arg-type]
    return None
