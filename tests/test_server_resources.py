"""What clients leave behind in the server: after twenty real WebSocket clients have come and
gone, the server has as many threads as before and its memory is back within 20 MB.

viser's callback pool kept every thread it made (7 → 27 threads after 20 clients) and glibc an
arena per thread (313 → 525 MB);
:class:`~rehab_dashboard.dashboard.server.callbacks.ElasticExecutor` and
:func:`~rehab_dashboard.dashboard.server.guards.bound_heap` give both back.
"""

from __future__ import annotations

import re
import sys
import threading
import time
from pathlib import Path

import pytest
from conftest import WireClient
from test_serve import Served

from rehab_dashboard.dashboard.panel.later import PLOTLY_AFTER_S
from rehab_dashboard.dashboard.server.callbacks import IDLE_THREAD_S, ElasticExecutor

DASHBOARD_BYTES = 1_500_000
"""What a client has received once its dashboard is built and its first result drawn."""


def test_the_elastic_executor_runs_calls_and_lets_idle_threads_end() -> None:
    idle = threading.Event()
    pool = ElasticExecutor(4, idle_s=0.2, name="elastic-test", on_idle=idle.set)
    gate = threading.Event()
    futures = [pool.submit(gate.wait, 5) for _ in range(4)]
    extra = pool.submit(lambda x: x * 2, 21)  # queued behind the four
    assert pool.threads == 4
    gate.set()
    assert [f.result(5) for f in futures] == [True] * 4 and extra.result(5) == 42
    boom = pool.submit(lambda: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        boom.result(5)
    deadline = time.monotonic() + 5
    while pool.threads and time.monotonic() < deadline:
        time.sleep(0.05)
    assert pool.threads == 0 and idle.wait(5)  # the hook ran when the last one ended
    assert pool.submit(lambda: "again").result(5) == "again"  # a new thread when needed
    pool.shutdown(wait=True)
    assert pool.threads == 0
    with pytest.raises(RuntimeError, match="after shutdown"):
        pool.submit(print)


def test_a_call_can_wait_for_every_call_submitted_before_it() -> None:
    """What a tab's disconnect does (Dashboard._disconnect): the clicks that came before it end
    first, however many threads run them; calls submitted after it, or for another client, are
    not waited for."""
    pool = ElasticExecutor(4, idle_s=0.5, name="earlier-test")
    done: list[str] = []
    later = threading.Event()

    def slow(name: str, s: float) -> None:
        time.sleep(s)
        done.append(name)

    pool.submit(slow, "click", 0.4)
    pool.submit(slow, "edit", 0.2)
    seen = pool.submit(lambda: (pool.wait_for_earlier(5.0), sorted(done)))
    pool.submit(later.wait, 5)  # after it: never waited for
    assert seen.result(5) == (True, ["click", "edit"])
    blocked = pool.submit(lambda: pool.wait_for_earlier(0.2))  # the later.wait call is earlier
    assert blocked.result(5) is False
    later.set()
    assert pool.wait_for_earlier(5.0)  # off the pool: everything submitted so far

    class Event:  # what viser passes a callback: it names its client
        def __init__(self, client_id: int) -> None:
            self.client_id = client_id

    other = threading.Event()
    pool.submit(lambda e: other.wait(5), Event(2))  # another tab's slow callback
    pool.submit(lambda e: slow("tab 1", 0.3), Event(1))
    own = pool.submit(lambda e: (pool.wait_for_earlier(2.0, e.client_id), sorted(done)), Event(1))
    assert own.result(5) == (True, ["click", "edit", "tab 1"])  # tab 2's call not waited for
    other.set()
    pool.shutdown(wait=True)


def _status(pid: int) -> tuple[float, int]:
    fields = dict(
        line.split(":", 1) for line in Path(f"/proc/{pid}/status").read_text().splitlines()
    )
    return int(fields["VmRSS"].split()[0]) / 1024, int(fields["Threads"])


def _visit(url: str, n: int) -> float:
    clients = [WireClient(url) for _ in range(n)]
    try:
        deadline = time.monotonic() + 300
        while any(c.bytes_received < DASHBOARD_BYTES for c in clients):
            assert time.monotonic() < deadline, [c.bytes_received for c in clients]
            time.sleep(0.25)
        time.sleep(PLOTLY_AFTER_S + 2.0)  # and the plotly figures that follow the first result
        return min(c.bytes_received for c in clients)
    finally:
        for c in clients:
            c.close()


def _settled(pid: int, threads: int, timeout: float = 60.0) -> tuple[float, int]:
    """The server's RSS and threads once its threads are back to ``threads`` (or the timeout)."""
    deadline = time.monotonic() + timeout
    time.sleep(IDLE_THREAD_S)
    while True:
        time.sleep(1.0)
        _, now = _status(pid)
        if now <= threads or time.monotonic() > deadline:
            time.sleep(1.0)  # the last thread gives the heap back as it ends
            return _status(pid)


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_twenty_clients_leave_no_threads_and_no_memory_behind() -> None:
    served = Served("--port", "0")
    try:
        url = "ws" + re.search(r"http://\S+", served.wait_for("serving")).group(0)[4:]
        _visit(url, 1)  # the first tab pays what the server loads once (imports, templates)
        time.sleep(8.0)
        idle_rss, idle_threads = _status(served.proc.pid)
        _visit(url, 20)
        rss, threads = _settled(served.proc.pid, idle_threads)
        assert threads == idle_threads, (idle_threads, threads)
        assert rss - idle_rss <= 20.0, f"RSS {idle_rss:.0f} MB idle, {rss:.0f} MB after 20 left"
    finally:
        served.kill()


def test_the_callback_pool_is_replaced_only_where_viser_keeps_it() -> None:
    import viser

    from rehab_dashboard.dashboard.server.callbacks import elastic_callbacks

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        executor = elastic_callbacks(server)
        assert server._thread_executor is executor and server.gui._thread_executor is executor
        with pytest.raises(RuntimeError, match="not where expected"):
            elastic_callbacks(server)  # a pool that is not viser's ThreadPoolExecutor: refused
    finally:
        server.stop()
    assert executor.threads == 0
