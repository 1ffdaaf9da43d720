"""The session state of each browser tab: debounced recompute, latest edit wins, last good kept."""

from __future__ import annotations

import threading
import time

import pytest

from rehab_dashboard.core.config import Config, ConfigError
from rehab_dashboard.core.simulation import SessionResult, run_session
from rehab_dashboard.dashboard.session import Outcome, SessionState
from rehab_dashboard.library.scenarios import scenario_config


@pytest.fixture
def state(warmed: Config):
    s = SessionState(warmed, debounce_s=0.01)
    assert s.wait_idle(20.0)
    yield s
    s.close()


def test_first_result_is_computed_at_start(state: SessionState, warmed: Config) -> None:
    assert state.result is not None
    assert state.result.config == warmed
    assert state.outcome is not None and state.outcome.status == "done"
    assert state.outcome.message.startswith("done in")


def test_edit_recomputes_off_the_calling_thread(state: SessionState) -> None:
    threads: list[str] = []
    state.on_outcome(lambda o: threads.append(threading.current_thread().name))
    state.edit({"controller.kp": 12})
    assert state.wait_idle(10.0)
    assert state.result is not None and state.result.config.controller.kp == pytest.approx(12)
    assert threads and threading.current_thread().name not in threads


def test_bad_value_is_refused_and_changes_nothing(state: SessionState) -> None:
    before, generation = state.config, state.generation
    with pytest.raises(ConfigError, match=r"controller\.kd"):
        state.edit({"controller.kd": 0.0})
    assert state.config == before
    assert state.generation == generation
    assert not state.busy


def test_an_edit_that_changes_nothing_schedules_nothing(state: SessionState) -> None:
    generation = state.generation
    state.edit({"controller.kp": state.config.controller.kp})
    assert state.generation == generation


def test_divergence_keeps_the_last_good_result(state: SessionState) -> None:
    good = state.result
    state.edit({"controller.kp": 5000})
    assert state.wait_idle(10.0)
    o = state.outcome
    assert o is not None and o.status == "diverged" and not o.ok
    assert "diverged at iteration" in o.message and "last good" in o.message
    assert o.result is not None and o.result.diverged
    assert o.shown is good and state.result is good
    state.edit({"controller.kp": 11})  # and the session goes on
    assert state.wait_idle(10.0)
    assert state.outcome is not None and state.outcome.status == "done"


def test_safety_limit_is_reported_but_shown(state: SessionState) -> None:
    state.edit({"session.torque_limit": 1.0})
    assert state.wait_idle(10.0)
    o = state.outcome
    assert o is not None and o.status == "limit" and o.ok
    assert "safety limit exceeded" in o.message
    assert o.shown is o.result


def _slow(delay: float, seen: list[Config], fail_kp: float | None = None):
    def compute(cfg: Config) -> SessionResult:
        seen.append(cfg)
        time.sleep(delay)
        if fail_kp is not None and cfg.controller.kp == fail_kp:
            raise RuntimeError("boom")
        return run_session(cfg.with_overrides({"session.iterations": 1}))

    return compute


def test_a_failing_computation_keeps_the_last_good_result(warmed: Config) -> None:
    s = SessionState(warmed, compute=_slow(0.0, [], fail_kp=13.0), debounce_s=0.005)
    try:
        assert s.wait_idle(10.0)
        good = s.result
        s.edit({"controller.kp": 13})
        assert s.wait_idle(10.0)
        assert s.outcome is not None and s.outcome.status == "error"
        assert "RuntimeError: boom" in s.outcome.message
        assert s.result is good and s.outcome.shown is good
        s.edit({"controller.kp": 14})
        assert s.wait_idle(10.0)
        assert s.outcome.status == "done"
    finally:
        s.close()


def test_rapid_edits_are_debounced_and_the_latest_wins(warmed: Config) -> None:
    seen: list[Config] = []
    s = SessionState(warmed, compute=_slow(0.03, seen), debounce_s=0.02, max_delay_s=0.15)
    published: list[Outcome] = []
    s.on_outcome(published.append)
    try:
        assert s.wait_idle(10.0)
        for i in range(30):
            s.edit({"controller.kp": 1.0 + i})
            time.sleep(0.004)
        assert s.wait_idle(10.0)
        kps = [c.controller.kp for c in seen[1:]]
        assert len(kps) < 15, f"not debounced: {len(kps)} computations for 30 edits"
        assert kps[-1] == pytest.approx(30.0)
        assert s.result is not None and s.result.config.controller.kp == pytest.approx(30.0)
        generations = [o.generation for o in published]
        assert generations == sorted(set(generations)), "a stale result was published"
        assert published[-1].generation == s.generation and not published[-1].superseded
    finally:
        s.close()


def test_edits_from_many_threads_end_at_a_consistent_state(warmed: Config) -> None:
    s = SessionState(warmed, compute=_slow(0.002, []), debounce_s=0.005)
    try:

        def worker(offset: int) -> None:
            for i in range(20):
                s.edit({"controller.rho": float(offset * 100 + i)})

        threads = [threading.Thread(target=worker, args=(n,)) for n in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        assert s.wait_idle(10.0)
        assert s.result is not None and s.result.config.controller.rho == s.config.controller.rho
    finally:
        s.close()


def test_load_replaces_the_config_and_tells_listeners(state: SessionState) -> None:
    loaded: list[Config] = []
    state.on_config(loaded.append)
    other = scenario_config("paper-constant-force")
    state.load(other)
    assert loaded == [other]
    assert state.wait_idle(10.0)
    assert state.result is not None and state.result.config == other


def test_close_stops_the_worker(warmed: Config) -> None:
    s = SessionState(warmed)
    threads = s._pool.threads
    s.close()
    assert threads and not any(t.is_alive() for t in threads)


def test_a_live_value_is_shown_but_a_roll_back_goes_to_the_value_before_typing(
    state: SessionState,
) -> None:
    """Typing K_P = 5000 passes through 5, 50 and 500: each runs and is shown as it is typed,
    but when 5000 diverges the config goes back to the gain before typing began, not to 500."""
    before = state.result
    assert before is not None
    kp0 = before.config.controller.kp
    for typed in (5, 50):
        state.edit({"controller.kp": typed}, live=True)
        assert state.wait_idle(10.0)
        o = state.outcome
        assert o is not None and o.ok and o.shown is o.result
        assert o.shown is not None and o.shown.config.controller.kp == typed  # shown at once
        assert state.result is before  # but not kept as the good result
    state.edit({"controller.kp": 5000})  # the value once typing paused
    assert state.wait_idle(10.0)
    o = state.outcome
    assert o is not None and o.status == "diverged"
    assert o.rolled_back == {"controller.kp": (5000.0, kp0)}
    assert state.config.controller.kp == kp0 and o.shown is before


def test_a_live_value_confirmed_when_typing_pauses_becomes_the_good_result(
    state: SessionState,
) -> None:
    state.edit({"controller.kp": 12}, live=True)
    assert state.wait_idle(10.0)
    live = state.outcome
    assert live is not None and live.ok and state.result is not live.result
    generation = state.generation
    state.edit({"controller.kp": 12})  # the same value, final: nothing to compute again
    assert state.generation == generation and not state.busy
    assert state.result is live.result
    state.edit({"controller.kp": 5000})  # a later divergence goes back to 12
    assert state.wait_idle(10.0)
    assert state.config.controller.kp == 12 and state.outcome.shown is live.result


def test_a_live_result_finishing_after_the_next_keystroke_stays_tentative(warmed: Config) -> None:
    """Keystrokes come faster than results: the result of "5" arrives after "50" was typed, and
    must not become the value a later roll-back goes to."""
    seen: list[Config] = []
    s = SessionState(warmed, compute=_slow(0.3, seen), debounce_s=0.0, max_delay_s=0.0)
    try:
        assert s.wait_idle(10.0)
        before = s.result
        s.edit({"controller.kp": 5}, live=True)
        while len(seen) < 2:  # "5" is computing
            time.sleep(0.01)
        s.edit({"controller.kp": 50}, live=True)
        assert s.wait_idle(10.0)
        assert [c.controller.kp for c in seen[1:]] == [5, 50]
        assert s.result is before
        s.edit({"controller.kp": 50})  # typing paused: 50 is final
        assert s.result is not None and s.result.config.controller.kp == 50
    finally:
        s.close()
