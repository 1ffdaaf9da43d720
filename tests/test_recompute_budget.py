"""The cost of a recompute is bounded per server, a newer edit cancels a running one, and Ctrl-C
stops the server within a few seconds while a long recompute runs."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import threading
import time

import pytest
from test_serve import ROOT, Served

from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.core.simulation import Cancelled, integrator_steps, run_session
from rehab_dashboard.dashboard.server.pool import DEFAULT_MAX_STEPS, RecomputePool, check_steps
from rehab_dashboard.dashboard.session import Outcome, SessionState
from rehab_dashboard.library.scenarios import scenario_config

START = scenario_config("paper-variable-force")
HEAVY = {"session.dt": 1e-4, "session.substeps": 100, "session.iterations": 100}
"""2·10⁸ integrator steps: a minute of a core (measured 64 s in the dashboard)."""
LONG = {"session.dt": 1e-4, "session.substeps": 100, "session.iterations": 20}
"""4·10⁷ steps, under no budget: about 12 s of a core."""


def test_integrator_steps_count_iterations_samples_substeps_and_controllers() -> None:
    assert integrator_steps(START) == 8 * 1000 * 1 * 2
    assert integrator_steps(START.with_overrides(HEAVY)) == 100 * 10_000 * 100 * 2
    assert integrator_steps(START, ["ilic"]) == 8000


def test_a_config_over_the_servers_budget_is_refused_naming_its_keys(warmed: object) -> None:
    heavy = START.with_overrides(HEAVY)
    with pytest.raises(ConfigError) as exc:
        check_steps(heavy, DEFAULT_MAX_STEPS)
    assert str(exc.value) == (
        "session: 2e+08 integrator steps per recompute (session.iterations=100 × 10000 steps of "
        "session.dt=0.0001 s × session.substeps=100 × 2 controllers); allowed: at most 1e+07 "
        "(this server's --max-steps)"
    )
    check_steps(heavy, None)
    check_steps(START, DEFAULT_MAX_STEPS)
    state = SessionState(START, max_steps=DEFAULT_MAX_STEPS)
    try:
        assert state.wait_idle(30)
        generation = state.generation
        with pytest.raises(ConfigError, match="--max-steps"):
            state.edit(HEAVY)
        with pytest.raises(ConfigError, match="--max-steps"):
            state.load(heavy)
        assert state.generation == generation and state.config == START
        state.edit({"session.substeps": 10})  # 160,000 steps: within the budget
        assert state.config.session.substeps == 10
    finally:
        state.close()
    with pytest.raises(ConfigError, match="--max-steps"):
        SessionState(heavy, max_steps=DEFAULT_MAX_STEPS)


def test_should_stop_ends_a_session_between_iterations() -> None:
    asked: list[int] = []

    def stop() -> bool:
        asked.append(1)
        return len(asked) > 3

    with pytest.raises(Cancelled, match="stopped before iteration 4 of ilic"):
        run_session(START, should_stop=stop, parallel=False)  # one controller after the other


def test_a_newer_edit_cancels_the_running_recompute(warmed: object) -> None:
    pool = RecomputePool(1, name="budget-test")
    state = SessionState(START, pool=pool)
    outcomes: list[Outcome] = []
    state.on_outcome(outcomes.append)
    try:
        assert state.wait_idle(30)
        state.edit(LONG)  # no budget on this state: 12 s of a core
        long_generation = state.generation
        deadline = time.monotonic() + 10
        while not pool.is_running(state) and time.monotonic() < deadline:
            time.sleep(0.01)
        assert pool.is_running(state)
        time.sleep(0.3)  # well inside the long run
        state.edit({**LONG, "session.iterations": 2})
        assert state.wait_idle(8.0), "the long recompute was not cancelled"
        assert [o.config.session.iterations for o in outcomes][-1] == 2
        assert long_generation not in [o.generation for o in outcomes]
    finally:
        state.close()
        pool.close()


def test_closing_a_session_stops_its_running_recompute(warmed: object) -> None:
    pool = RecomputePool(1, name="budget-test")
    state = SessionState(START.with_overrides(LONG), pool=pool)
    try:
        deadline = time.monotonic() + 10
        while not pool.is_running(state) and time.monotonic() < deadline:
            time.sleep(0.01)
        assert pool.is_running(state)
        closer = threading.Thread(target=state.close, kwargs={"timeout": 0})
        closer.start()
        closer.join(5)
        assert pool.wait_not_running(state, 5.0), "the recompute ran on after close"
    finally:
        state.close()
        pool.close()


def test_serve_refuses_a_start_config_over_the_budget() -> None:
    sets = [x for k, v in HEAVY.items() for x in ("--set", f"{k}={v}")]
    p = subprocess.run(
        [sys.executable, "-m", "rehab_dashboard", "serve", *sets],
        capture_output=True, text=True, timeout=60, cwd=ROOT,
    )  # fmt: skip
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert "allowed: at most 1e+07 (this server's --max-steps)" in p.stderr


@pytest.mark.slow
def test_ctrl_c_stops_the_server_while_a_long_recompute_runs(wire_client) -> None:
    sets = [x for k, v in HEAVY.items() for x in ("--set", f"{k}={v}")]
    served = Served("--port", "0", *sets, "--max-steps", "1000000000")
    try:
        line = served.wait_for("serving", timeout=120)
        url = re.search(r"http://\S+", line).group(0)
        client = wire_client("ws" + url.removeprefix("http"))  # its first recompute: a minute
        deadline = time.monotonic() + 60
        while client.bytes_received < 100_000:  # the dashboard of that client is built and sent
            assert time.monotonic() < deadline, served.err
            time.sleep(0.1)
        time.sleep(1.0)  # the recompute runs
        began = time.monotonic()
        served.proc.send_signal(signal.SIGINT)
        code = served.proc.wait(timeout=60)
        took = time.monotonic() - began
        assert code == 0
        assert took < 5.0, f"SIGINT took {took:.1f} s to stop the server"
        served.wait_for("stopped", timeout=5.0)
        assert not any("Traceback" in e for e in served.err), served.err
    finally:
        served.kill()
