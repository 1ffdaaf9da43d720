"""The composition root of the browser dashboard: :class:`Dashboard` (the server, one session per
tab, in :mod:`.dashboard`) and :func:`serve` (``rehab-dashboard serve``, in :mod:`.serve`)."""

from rehab_dashboard.dashboard.app.dashboard import (
    DEFAULT_MAX_ITERATIONS,
    TITLE,
    ClientSession,
    Dashboard,
    check_host,
    extension_tabs,
    is_loopback,
    warm_up,
)
from rehab_dashboard.dashboard.app.serve import serve

__all__ = [
    "DEFAULT_MAX_ITERATIONS",
    "TITLE",
    "ClientSession",
    "Dashboard",
    "check_host",
    "extension_tabs",
    "is_loopback",
    "serve",
    "warm_up",
]
