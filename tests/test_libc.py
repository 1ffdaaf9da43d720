"""The C library's heap (``core/libc``): a process that runs sessions keeps what one frees for the
next, unless its environment chose glibc's heap options; the dashboard's server keeps a smaller
heap that still holds a session."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

from rehab_dashboard.core.libc import (
    MMAP_THRESHOLD,
    TRIM_THRESHOLD,
    c_library,
    heap_options_from_environment,
)
from rehab_dashboard.dashboard.server import guards

SERVER = (guards.MMAP_THRESHOLD, guards.TRIM_THRESHOLD)

pytestmark = pytest.mark.skipif(sys.platform != "linux", reason="glibc's heap")

FAULTS = textwrap.dedent(
    """
    import gc, resource, sys
    from rehab_dashboard import make_config, run_session
    if sys.argv[1] == "server":
        from rehab_dashboard.dashboard.server.guards import keep_heap_small
        assert keep_heap_small()
    cfg = make_config("paper-variable-force", overrides={"session.iterations": int(sys.argv[2])})
    for _ in range(3):
        run_session(cfg)
    gc.collect()
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(10):
        run_session(cfg)
    print((resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before) / 10)
    """
)
"""Page faults per session of some iterations, over ten sessions after three: in a plain
process, or (``server``) with the dashboard server's heap."""


def _clean_environment(**env: str) -> dict[str, str]:
    clean = {k: v for k, v in os.environ.items() if not k.startswith("MALLOC_")}
    clean.pop("GLIBC_TUNABLES", None)
    return {**clean, **env}


def _faults(kind: str, iterations: int, **env: str) -> float:
    done = subprocess.run(
        [sys.executable, "-c", FAULTS, kind, str(iterations)], env=_clean_environment(**env),
        capture_output=True, text=True, timeout=300, check=True,
    )  # fmt: skip
    return float(done.stdout.split()[-1])


@pytest.mark.parametrize(("iterations", "most", "fresh"), [(8, 100, 150), (30, 250, 1000)])
def test_a_process_runs_its_later_sessions_on_the_pages_the_earlier_ones_freed(
    iterations: int, most: int, fresh: int
) -> None:
    """A session's arrays (2.4 MB at 8 iterations, 8.6 MB at 30): on the kept heap a later
    session faults in at most ``most`` fresh pages, as the helper thread's arena falls (2 or 48
    here at 8 iterations; 2–5 or 122–124 at 30, in 3 processes of 8 of this code and of the code
    before it alike); with glibc's trim threshold fixed at its first 128 KiB (an environment
    that sets it keeps it) every session faults in more than ``fresh``: 250 or 550 here at 8
    iterations, as the arenas fall, and some 3 000 at 30. (glibc left alone faults in as many
    in most processes, and in 2 a session in some.)"""
    kept = _faults("plain", iterations)
    own = _faults("plain", iterations, MALLOC_TRIM_THRESHOLD_="131072")
    assert kept < most, kept
    assert own > fresh, own


def test_the_servers_smaller_heap_still_holds_a_session() -> None:
    """The server gives large blocks pages of their own and trims its heap early (so closed
    tabs' memory goes back), yet a session's arrays stay on the heap's pages."""
    assert _faults("server", 8) < 100


def _thresholds(code: str, **env: str) -> str:
    done = subprocess.run(
        [sys.executable, "-c", code + "\nprint(libc.heap_thresholds())"],
        env=_clean_environment(**env), capture_output=True, text=True, timeout=120, check=True,
    )  # fmt: skip
    return done.stdout.split("\n")[-2]


def test_importing_the_simulation_sets_the_thresholds_unless_they_were_chosen() -> None:
    """Importing the simulation keeps freed memory; thresholds the process set before (the
    server's) and an environment's own options stay."""
    plain = "from rehab_dashboard.core import libc\nimport rehab_dashboard.core.simulation"
    assert _thresholds(plain) == str((MMAP_THRESHOLD, TRIM_THRESHOLD))
    assert _thresholds(plain, MALLOC_TOP_PAD_="0") == "None"
    chosen = (
        "from rehab_dashboard.core import libc\n"
        f"assert libc.set_heap_thresholds(*{SERVER})\n"
        "import rehab_dashboard.core.simulation"
    )
    assert _thresholds(chosen) == str(SERVER)
    server = (  # the server's order: the dashboard (and the simulation) first, then its heap
        "from rehab_dashboard.dashboard.app import dashboard\n"
        "from rehab_dashboard.core import libc\n"
        "dashboard.tune_process()"
    )
    assert _thresholds(server) == str(SERVER)


def test_glibcs_heap_thresholds_in_the_environment_are_the_processs_own() -> None:
    assert not heap_options_from_environment({})
    assert not heap_options_from_environment({"GLIBC_TUNABLES": "glibc.pthread.rseq=0"})
    assert not heap_options_from_environment({"GLIBC_TUNABLES": "glibc.malloc.arena_max=2"})
    assert not heap_options_from_environment({"MALLOC_ARENA_MAX": "2"})
    for name in ("MALLOC_TRIM_THRESHOLD_", "MALLOC_MMAP_THRESHOLD_", "MALLOC_TOP_PAD_"):
        assert heap_options_from_environment({name: "0"})
    tunables = "glibc.malloc.arena_max=2:glibc.malloc.trim_threshold=1"
    assert heap_options_from_environment({"GLIBC_TUNABLES": tunables})


def test_the_c_library_is_glibcs_here() -> None:
    assert hasattr(c_library(), "mallopt") and hasattr(c_library(), "malloc_trim")
    assert MMAP_THRESHOLD < TRIM_THRESHOLD
