"""Many clients on one server: a shared recompute pool taken in turns, a per-client iteration cap,
nothing left behind by a client that disconnects, and no traceback for a malformed message."""

from __future__ import annotations

import gc
import logging
import threading
import time
import weakref

import pytest
from conftest import WireClient, wait_until

from rehab_dashboard.core.config import Config, ConfigError
from rehab_dashboard.core.simulation import SessionResult, run_session
from rehab_dashboard.dashboard.app import Dashboard
from rehab_dashboard.dashboard.server.guards import (
    RELEASE_AFTER_S,
    keep_heap_small,
    release_memory,
)
from rehab_dashboard.dashboard.server.pool import (
    THREADS_PER_WORKER,
    RecomputePool,
    default_workers,
)
from rehab_dashboard.dashboard.session import SessionState


class Recorder:
    """A compute function that takes ``delay`` seconds and logs who computed what, in order."""

    def __init__(self, delay: float) -> None:
        self.delay = delay
        self.lock = threading.Lock()
        self.log: list[tuple[str, str, float]] = []  # (who, "start"|"end", kp)
        self.result = run_session(
            Config().with_overrides({"session.iterations": 2, "fuzzy.enabled": False})
        )

    def compute_for(self, who: str):
        def compute(cfg: Config) -> SessionResult:
            with self.lock:
                self.log.append((who, "start", cfg.controller.kp))
            time.sleep(self.delay)
            with self.lock:
                self.log.append((who, "end", cfg.controller.kp))
            return self.result

        return compute

    def starts(self, who: str) -> list[float]:
        with self.lock:
            return [kp for w, what, kp in self.log if w == who and what == "start"]


def test_pool_is_sized_to_the_cores() -> None:
    pool = RecomputePool()
    try:
        assert pool.workers == default_workers() >= 1
        assert len(pool.threads) == pool.workers * THREADS_PER_WORKER
    finally:
        pool.close()
    assert not any(t.is_alive() for t in pool.threads)


def test_a_burst_does_not_starve_another_client_and_the_latest_edit_wins(warmed: Config) -> None:
    pool = RecomputePool(1)
    rec = Recorder(delay=0.03)
    a = SessionState(warmed, compute=rec.compute_for("a"), pool=pool, debounce_s=0.0)
    b = SessionState(warmed, compute=rec.compute_for("b"), pool=pool, debounce_s=0.0)
    try:
        assert a.wait_idle(10.0) and b.wait_idle(10.0)
        stop = threading.Event()
        sent: list[float] = []

        def burst() -> None:
            kp = 10.0
            while not stop.is_set():
                kp += 0.001
                a.edit({"controller.kp": kp})
                sent.append(kp)
                time.sleep(0.001)

        t = threading.Thread(target=burst)
        t.start()
        wait_until(lambda: len(rec.starts("a")) >= 4)
        with rec.lock:
            mark = len(rec.log)
        b.edit({"controller.kp": 21.0})
        wait_until(lambda: 21.0 in rec.starts("b"))
        with rec.lock:
            after = rec.log[mark:]
        stop.set()
        t.join()
        # Between b's edit and b's recompute, a started at most one recompute: the one the
        # single worker may have picked just before b asked.
        b_start = after.index(("b", "start", 21.0))
        assert sum(1 for w, what, _ in after[:b_start] if w == "a" and what == "start") <= 1
        assert a.wait_idle(10.0) and b.wait_idle(10.0)
        # The burst cost far fewer recomputes than edits, and the last edit was computed.
        a_starts = rec.starts("a")
        assert len(a_starts) < len(sent) / 3
        assert a_starts[-1] == pytest.approx(sent[-1])
        assert a.result is not None and a.outcome is not None
        assert a.outcome.config.controller.kp == pytest.approx(sent[-1])
    finally:
        a.close()
        b.close()
        pool.close()


def test_clients_take_turns_on_every_worker(warmed: Config) -> None:
    pool = RecomputePool(2)
    rec = Recorder(delay=0.02)
    names = [f"c{i}" for i in range(6)]
    states = [
        SessionState(warmed, compute=rec.compute_for(n), pool=pool, debounce_s=0.0) for n in names
    ]
    try:
        for s in states:
            assert s.wait_idle(10.0)
        with rec.lock:
            rec.log.clear()
        # Every client edits three times in a row, as fast as it can: each burst is one job.
        for round_ in range(3):
            for s in states:
                s.edit({"controller.kp": 10.0 + round_ + 0.5})
        for s in states:
            assert s.wait_idle(10.0)
        counts = [len(rec.starts(n)) for n in names]
        assert all(1 <= c <= 3 for c in counts), counts
        # No client ran twice at once.
        for n in names:
            running = 0
            with rec.lock:
                for w, what, _ in rec.log:
                    if w == n:
                        running += 1 if what == "start" else -1
                        assert running <= 1
    finally:
        for s in states:
            s.close()
        pool.close()


def test_a_result_being_shown_holds_no_core(warmed: Config) -> None:
    """Only ``workers`` recomputes run at a time, but while one client's result is being shown
    (its listeners: the plots, the pauses between the page's message windows) another client's
    recompute runs."""
    pool = RecomputePool(1)
    rec = Recorder(delay=0.02)
    running, most = [0], [0]
    lock = threading.Lock()
    b_computes = threading.Event()

    def counted(who: str):
        inner = rec.compute_for(who)

        def compute(cfg: Config) -> SessionResult:
            with lock:
                running[0] += 1
                most[0] = max(most[0], running[0])
            if who == "b":
                b_computes.set()
            try:
                return inner(cfg)
            finally:
                with lock:
                    running[0] -= 1

        return compute

    a = SessionState(warmed, compute=counted("a"), pool=pool, debounce_s=0.0)
    b = SessionState(warmed, compute=counted("b"), pool=pool, debounce_s=0.0)
    c = SessionState(warmed, compute=counted("c"), pool=pool, debounce_s=0.0)
    seen: list[bool] = []
    try:
        for s in (a, b, c):
            assert s.wait_idle(10.0)
        b_computes.clear()
        # a's result is shown until b computes: with the core held while showing, never
        a.on_outcome(lambda _o: seen.append(b_computes.wait(10.0)))
        a.edit({"controller.kp": 11.0})
        wait_until(lambda: 11.0 in rec.starts("a"))
        b.edit({"controller.kp": 12.0})
        c.edit({"controller.kp": 13.0})
        for s in (a, b, c):
            assert s.wait_idle(20.0)
        assert seen == [True]
        assert most[0] == 1  # one worker: never two recomputes at once
        assert (rec.starts("b")[-1], rec.starts("c")[-1]) == (12.0, 13.0)
    finally:
        for s in (a, b, c):
            s.close()
        pool.close()


def test_close_drops_a_waiting_recompute_and_publishes_nothing(warmed: Config) -> None:
    pool = RecomputePool(1)
    rec = Recorder(delay=0.05)
    blocker = SessionState(warmed, compute=rec.compute_for("blocker"), pool=pool, debounce_s=0.0)
    waiting = SessionState(warmed, compute=rec.compute_for("waiting"), pool=pool, debounce_s=0.0)
    try:
        assert blocker.wait_idle(10.0) and waiting.wait_idle(10.0)
        outcomes: list[object] = []
        waiting.on_outcome(outcomes.append)
        blocker.edit({"controller.kp": 12.0})
        wait_until(lambda: 12.0 in rec.starts("blocker"))
        waiting.edit({"controller.kp": 13.0})
        waiting.close()
        assert blocker.wait_idle(10.0)
        time.sleep(0.1)
        assert 13.0 not in rec.starts("waiting")
        assert outcomes == []
        assert pool.pending == 0
    finally:
        blocker.close()
        pool.close()


def test_max_iterations_caps_edits_and_loads(warmed: Config) -> None:
    s = SessionState(warmed, max_iterations=10)
    try:
        assert s.wait_idle(20.0)
        before = s.config
        with pytest.raises(ConfigError, match=r"session\.iterations: 11 .*allowed: \[1, 10\]"):
            s.edit({"session.iterations": 11})
        with pytest.raises(ConfigError, match=r"allowed: \[1, 10\]"):
            s.load(warmed.with_overrides({"session.iterations": 500}))
        assert s.config == before
        assert s.edit({"session.iterations": 10}).session.iterations == 10
    finally:
        s.close()
    with pytest.raises(ConfigError, match=r"session\.iterations: 20 .*allowed: \[1, 10\]"):
        SessionState(warmed.with_overrides({"session.iterations": 20}), max_iterations=10)


# -- a real server -----------------------------------------------------------------------------
def _our_threads() -> set[str]:
    """Live threads, leaving out viser's callback executor (a bounded pool it keeps)."""
    return {
        f"{t.name}#{t.ident}"
        for t in threading.enumerate()
        if not t.name.startswith("ThreadPoolExecutor")
    }


def test_a_disconnected_client_leaves_no_thread_behind(warmed: Config) -> None:
    dashboard = Dashboard(warmed, port=0, extensions=())
    try:
        first = WireClient(dashboard.ws_url)
        wait_until(lambda: dashboard.sessions, timeout=20.0)
        first.close()
        wait_until(lambda: not dashboard.sessions, timeout=20.0)
        time.sleep(0.3)  # timers of the first client's last render end
        baseline = _our_threads()
        clients = [WireClient(dashboard.ws_url) for _ in range(4)]
        wait_until(lambda: len(dashboard.sessions) == 4, timeout=30.0)
        sessions = list(dashboard.sessions.values())
        for s in sessions:
            assert s.state.wait_idle(20.0)
            s.state.edit({"controller.kp": 13.0})
        assert len(_our_threads() - baseline) >= 4  # one playback thread each
        states = [weakref.ref(x.state) for x in sessions]
        guis = [weakref.ref(x.gui) for x in sessions]
        del sessions, s
        for c in clients:
            c.close()
        wait_until(lambda: not dashboard.sessions, timeout=20.0)
        wait_until(lambda: all(getattr(r(), "_closed", True) for r in states), timeout=10.0)
        wait_until(lambda: _our_threads() <= baseline, timeout=10.0)
        assert dashboard.pool.pending == 0
        executor = [t for t in threading.enumerate() if t.name.startswith("ThreadPoolExecutor")]
        assert len(executor) <= 64
        # The closed sessions can be collected: nothing of the server still holds them.
        refs = states + guis

        def collected() -> bool:
            gc.collect()
            return all(r() is None for r in refs)

        wait_until(collected, timeout=5.0)
    finally:
        dashboard.stop()
    assert not any(t.is_alive() for t in dashboard.pool.threads)


def test_a_wrong_type_sent_over_the_protocol_is_dropped_without_traceback(
    warmed: Config, caplog: pytest.LogCaptureFixture
) -> None:
    dashboard = Dashboard(warmed, port=0, extensions=())
    client = None
    try:
        client = WireClient(dashboard.ws_url)
        session = wait_until(lambda: next(iter(dashboard.sessions.values()), None), timeout=20.0)
        assert session.state.wait_idle(20.0)
        kp = session.gui.bindings.by_key["controller.kp"]
        before = session.state.config
        caplog.set_level(logging.WARNING)
        uuid = kp._impl.uuid
        # K_P is a text field: values of another type are dropped ...
        for bad in ([1, 2], None, True, float("nan"), {"x": 1}, 14.0):
            client.send({"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": bad}})
        client.send({"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"nope": 1}})
        wait_until(lambda: sum("dropped" in r.getMessage() for r in caplog.records) >= 7)
        # ... text that is no number is refused out loud by the config, changing nothing ...
        client.send({"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": "abc"}})
        wait_until(
            lambda: "abc" in session.gui.status_text and "not a number" in session.gui.status_text
        )
        assert session.state.config == before
        # ... and the same client's good value still goes through.
        client.send({"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": "14"}})
        wait_until(lambda: session.state.config.controller.kp == pytest.approx(14.0))
        gc.collect()  # an unretrieved task exception would be logged when collected
        time.sleep(0.2)
        errors = [r for r in caplog.records if r.levelno >= logging.ERROR or r.exc_info]
        assert errors == []
        shown = [r.getMessage() for r in caplog.records if "dropped" in r.getMessage()]
        assert any("[1, 2]" in m and "K_P" in m for m in shown), shown
        assert all(len(m) < 300 for m in shown)
    finally:
        if client is not None:
            client.close()
        dashboard.stop()


def test_a_class_leaving_at_once_costs_one_collection() -> None:
    """Thirty tabs leaving together ask thirty times for memory back; a full collection (it
    holds the GIL) runs once, after the last, on a thread of its own, and one asked to wait
    runs at once in the caller's thread."""
    collections: list[tuple[str, int]] = []

    def seen(phase: str, info: dict[str, int]) -> None:
        if phase == "start":
            collections.append((threading.current_thread().name, info["generation"]))

    gc.callbacks.append(seen)
    try:
        for _ in range(30):
            release_memory()
        wait_until(lambda: ("release-memory", 2) in collections, timeout=RELEASE_AFTER_S + 10)
        time.sleep(RELEASE_AFTER_S + 0.5)
        assert [c for c in collections if c[0] == "release-memory"] == [("release-memory", 2)]
        release_memory(wait=True)
        assert (threading.current_thread().name, 2) in collections
    finally:
        gc.callbacks.remove(seen)


def test_large_blocks_keep_pages_of_their_own() -> None:
    """glibc's mmap threshold is fixed (it would follow every large block freed up to 32 MB,
    and the heap would keep what tabs free): mallopt accepts it on this system."""
    assert keep_heap_small() is True
