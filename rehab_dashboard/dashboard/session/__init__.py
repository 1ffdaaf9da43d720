"""One dashboard session: its state (:mod:`.state`, thread-safe, one per browser tab) and what a
recompute produced (:mod:`.outcome`)."""

from rehab_dashboard.dashboard.session.outcome import Compute, Outcome, Status, classify
from rehab_dashboard.dashboard.session.state import SessionState

__all__ = ["Compute", "Outcome", "SessionState", "Status", "classify"]
