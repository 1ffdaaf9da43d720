"""``rehab-dashboard serve``: check the arguments, warm the kernels up, print the addresses and
serve until SIGINT or SIGTERM (see :func:`serve`)."""

from __future__ import annotations

import logging
import signal
import sys
import threading
from collections.abc import Callable, Sequence
from types import FrameType
from typing import TextIO

from rehab_dashboard.core.config import Config, ConfigError
from rehab_dashboard.core.jit import compiled_here
from rehab_dashboard.core.simulation import SessionResult
from rehab_dashboard.dashboard.app.dashboard import Dashboard, is_loopback, warm_up
from rehab_dashboard.dashboard.server.access import AccessPolicy, new_token
from rehab_dashboard.dashboard.server.address import (
    DEFAULT_MAX_ITERATIONS,
    check_host,
    lan_address,
)
from rehab_dashboard.dashboard.server.pool import DEFAULT_MAX_STEPS, check_steps
from rehab_dashboard.dashboard.tabs.classroom_tab import qr_terminal
from rehab_dashboard.dashboard.tabs.sessions_store import LibrarySettings

__all__ = ["serve"]

log = logging.getLogger(__name__)


def serve(
    config: Config,
    *,
    host: str = "127.0.0.1",
    port: int = 8080,
    out: TextIO | None = None,
    ready: Callable[[Dashboard], None] | None = None,
    token: str | None = None,
    no_token: bool = False,
    allow_origins: Sequence[str] = (),
    max_iterations: int | None = DEFAULT_MAX_ITERATIONS,
    classroom: bool = False,
    student_token: str | None = None,
    save_hand_in: Callable[[str, SessionResult], object] | None = None,
    max_steps: int | None = DEFAULT_MAX_STEPS,
    library: LibrarySettings | None = None,
) -> int:
    """Run the dashboard until SIGINT/SIGTERM; returns the exit code (0).

    ``token`` fixes the access token (default: a new random one), ``no_token`` asks for none (the
    Origin check stays), ``allow_origins`` lists other origins whose pages may connect (see
    :mod:`rehab_dashboard.dashboard.server.access`), ``max_iterations`` caps ``session.iterations``
    per client (None: no cap beyond the config's own). ``classroom`` serves a teacher's address
    and the students' (``student_token``, default a new random one), with the students' QR code
    printed; ``save_hand_in(name, result)`` keeps each hand-in in the teacher's library;
    ``max_steps`` bounds the integrator steps of one recompute
    (:func:`~rehab_dashboard.dashboard.server.pool.check_steps`); ``library`` is how every tab's
    *Sessions* tab uses the session library (``--store``, ``--library``, ``--library-warn-mb``;
    None: the defaults).
    """
    out = out or sys.stdout
    check_host(host)
    if max_iterations is not None and config.session.iterations > max_iterations:
        raise ConfigError(
            f"session.iterations: {config.session.iterations} is out of range; allowed: "
            f"[1, {max_iterations}] (--max-iterations)"
        )
    check_steps(config, max_steps)
    if no_token and not is_loopback(host):
        raise ConfigError(
            f"--no-token: not allowed with --host {host}; a dashboard that listens beyond this "
            "machine must ask for its token (any page whose name resolves to this machine could "
            "use it); allowed: --no-token with a loopback --host such as 127.0.0.1"
        )
    if classroom and no_token:
        raise ConfigError(
            "--no-token: not allowed with --classroom; the teacher's and the students' "
            "addresses are told apart by their tokens"
        )
    access = AccessPolicy(
        token=None if no_token else (token or new_token()),
        allowed_origins=tuple(allow_origins),
        loopback_only=is_loopback(host),
        student_token=(student_token or new_token()) if classroom else None,
    )
    if no_token:
        log.warning(
            "--no-token: any program on this machine that can reach the port can use the "
            "dashboard and its session library (pages of other sites are still refused)"
        )
    if not is_loopback(host):
        log.warning(
            "listening on %s: anyone on that network who has the printed address (it holds "
            "the access token) can open and use the dashboard",
            host,
        )
    print("rehab-dashboard: preparing the simulation (the first start after an install compiles "
          "it for this machine, about a minute)", file=out, flush=True)  # fmt: skip
    compiled = compiled_here()
    seconds = warm_up(config)
    log.info("kernels ready in %.1f s", seconds)
    if compiled_here() > compiled:  # not all found in numba's cache: compiled now, and kept
        print(f"rehab-dashboard: compiled in {seconds:.0f} s; later starts reuse it", file=out)
    stop = threading.Event()

    def _stop(_sig: int, _frame: FrameType | None) -> None:
        stop.set()

    # Ctrl-C interrupts the start-up as usual; the handlers only take over once it serves.
    dashboard = Dashboard(
        config,
        host=host,
        port=port,
        access=access,
        max_iterations=max_iterations,
        classroom=classroom,
        save_hand_in=save_hand_in,
        max_steps=max_steps,
        library=library,
    )
    previous = {s: signal.signal(s, _stop) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        if port != 0 and dashboard.port != port:
            print(f"rehab-dashboard: port {port} is in use; serving on {dashboard.port}", file=out)
        if dashboard.student_url is not None:
            url = dashboard.url
            if not is_loopback(host):
                url = url.replace("127.0.0.1", lan_address(), 1)
            print(f"rehab-dashboard: classroom of {config.scenario}", file=out)
            print(f"rehab-dashboard: the teacher opens {url}", file=out)
            print(f"rehab-dashboard: students open {dashboard.student_url}", file=out)
            print(qr_terminal(dashboard.student_url), file=out)
        else:
            print(f"rehab-dashboard: serving {config.scenario} at {dashboard.url}", file=out)
        print("rehab-dashboard: press Ctrl-C to stop", file=out, flush=True)
        if ready is not None:
            ready(dashboard)
        while not stop.wait(0.5):
            pass
    finally:
        dashboard.stop()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        print("rehab-dashboard: stopped", file=out, flush=True)
    return 0
