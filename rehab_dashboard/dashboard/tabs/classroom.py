"""The classroom: one teacher's tab drives the students' tabs (``serve --classroom``).

Every tab is a :class:`Member` with a role, from the token its address carries (see
:mod:`~rehab_dashboard.dashboard.server.access`). :class:`Classroom` is shared by all of them:

* **Follow me**: while the teacher's *Follow me* is on, every student tab that follows shows
  the teacher's config and result (adopted as data, never recomputed:
  :meth:`~rehab_dashboard.dashboard.session.SessionState.adopt`), iteration, time, playback and
  camera, as the teacher changes them. A student leaves by editing anything, or with *Leave*
  (their tab keeps the teacher's session as their own copy), and comes back with *Follow*.
* **Hand out**: the teacher's session on screen goes to every student tab (they start from
  it, following or not).
* **Collect**: a student hands in the session on their tab under their name; the teacher
  compares any two hand-ins, or one with their own.
* **Lock**: the teacher chooses what students may change (:data:`LOCKS`); a locked key is
  disabled on their tabs and refused by their sessions.

The hub never blocks a callback thread on the students: what goes to followers runs on a small
pool of its own (:data:`FAN_OUT_THREADS`). The tabs' widgets are in
:mod:`~rehab_dashboard.dashboard.tabs.classroom_tab`.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import viser

from rehab_dashboard.core.simulation import SessionResult
from rehab_dashboard.dashboard.server.callbacks import ElasticExecutor
from rehab_dashboard.dashboard.server.guards import release_memory
from rehab_dashboard.dashboard.session import Outcome, SessionState

__all__ = [
    "FAN_OUT_THREADS",
    "LOCKS",
    "Classroom",
    "HandIn",
    "Member",
    "lock_message",
    "place_camera",
]

log = logging.getLogger(__name__)

FAN_OUT_THREADS = 16
"""Threads that carry the teacher's changes to the followers. A follower's update is mostly
waiting (the pauses between the page's message windows, see
:meth:`~rehab_dashboard.dashboard.panel.playback.Playback.scene_next_window`), so more
threads than cores let thirty followers wait at once; their chart data is built once for all
(:mod:`rehab_dashboard.reporting.figures._cache`)."""

LOCKS: dict[str, tuple[str, ...] | None] = {
    "everything": None,
    "the recovery level only": ("limb.recovery", "limb.recovery_end"),
    "the patient only": ("limb.",),
    "nothing": (),
}
"""What students may change, by the name the teacher picks: key prefixes (None: no lock)."""


def _allowed(key: str, prefixes: tuple[str, ...] | None) -> bool:
    return prefixes is None or any(
        key == p or (p.endswith(".") and key.startswith(p)) for p in prefixes
    )


def lock_message(keys: Mapping[str, Any] | list[str], lock: str) -> str | None:
    """The refusal of a change to ``keys`` under the lock named ``lock`` (None: allowed)."""
    prefixes = LOCKS.get(lock)
    locked = sorted(k for k in keys if not _allowed(k, prefixes))
    if not locked:
        return None
    shown = ", ".join(locked[:3]) + (f" and {len(locked) - 3} more" if len(locked) > 3 else "")
    return f"{shown}: locked by the teacher; students may change {lock} now"


@dataclass
class Member:
    """One tab of the classroom."""

    client: viser.ClientHandle
    role: str
    state: SessionState
    gui: Any
    """The tab's :class:`~rehab_dashboard.dashboard.panel.sidebar.DashboardGui`."""
    name: str = ""
    following: bool = True
    tab: Any = None
    """Its :class:`~rehab_dashboard.dashboard.tabs.classroom_tab.ClassroomTab`."""

    @property
    def client_id(self) -> int:
        """The viser client's id."""
        return int(self.client.client_id)


@dataclass(frozen=True)
class HandIn:
    """A session a student handed in."""

    name: str
    result: SessionResult
    number: int
    """Its place in the order of hand-ins (1 for the first)."""
    unsaved: str | None = None
    """Why the teacher's library could not keep it (None: kept, or no library)."""

    @property
    def title(self) -> str:
        """How it is listed: ``3. Ana``."""
        return f"{self.number}. {self.name}"


@dataclass
class _Presenter:
    member: Member | None = None
    outcome: Outcome | None = None
    iteration: int = 1
    time: float = 0.0
    playing: bool = False
    camera: tuple[Any, Any] | None = None
    callbacks: list[Callable[[], None]] = field(default_factory=list)


class Classroom:
    """The classroom's shared state (see the module docstring).

    ``student_url`` is the address students open; ``save_hand_in(name, result)`` (optional)
    also keeps a hand-in in the teacher's session library.
    """

    def __init__(
        self,
        *,
        student_url: str,
        save_hand_in: Callable[[str, SessionResult], object] | None = None,
    ) -> None:
        self.student_url = student_url
        self._save_hand_in = save_hand_in
        self._lock = threading.RLock()
        self._members: dict[int, Member] = {}
        self._presenter = _Presenter()
        self.lock = "everything"
        self.hand_ins: list[HandIn] = []
        self._pool = ElasticExecutor(FAN_OUT_THREADS, name="classroom", on_idle=release_memory)
        """Its threads end when the class is idle (:mod:`~.server.callbacks`)."""
        self._changed: list[tuple[int | None, Callable[[], None]]] = []
        """Listeners of changes, each with the client id of the tab it belongs to (it goes when
        that tab leaves: a listener kept would keep the tab's whole dashboard alive)."""

    # -- members ----------------------------------------------------------------------------
    def join(self, member: Member) -> Member:
        """Add a tab; a student joins following (and is shown the teacher's view if there is
        one)."""
        member.state.permit = lambda changes: self._permit(member, changes)
        # a result's surface and scene wait behind every follower's status and plots (FIFO)
        member.gui.defer = lambda job: self._submit(member, lambda _: job())
        with self._lock:
            self._members[member.client_id] = member
        if member.role == "student":
            self._apply_lock(member)
            if member.following:
                self._submit(member, self._catch_up)
        self._tell()
        return member

    def leave_class(self, client_id: int) -> None:
        """Forget a tab that went."""
        with self._lock:
            member = self._members.pop(client_id, None)
            if member is not None and self._presenter.member is member:
                self._presenter.member = None
                self._presenter.outcome = None
            self._changed = [(c, f) for c, f in self._changed if c != client_id]
        self._tell()

    def members(self, role: str | None = None) -> list[Member]:
        """The tabs connected now (of one role)."""
        with self._lock:
            return [m for m in self._members.values() if role is None or m.role == role]

    def counts(self) -> tuple[int, int]:
        """``(students connected, students following)``."""
        students = self.members("student")
        return len(students), sum(m.following for m in students)

    @property
    def presenting(self) -> Member | None:
        """The teacher's tab whose *Follow me* is on."""
        with self._lock:
            return self._presenter.member

    def on_change(self, listener: Callable[[], None], member: Member | None = None) -> None:
        """Call ``listener()`` when members, counts, hand-ins or the lock change (until
        ``member``'s tab leaves, when one is given)."""
        with self._lock:
            self._changed.append((None if member is None else member.client_id, listener))

    def _tell(self) -> None:
        with self._lock:
            listeners = [listener for _, listener in self._changed]
        for listener in listeners:
            try:
                listener()
            except Exception:
                log.exception("classroom listener failed")

    def close(self) -> None:
        """Stop carrying changes."""
        self._pool.shutdown(wait=False, cancel_futures=True)

    # -- follow me --------------------------------------------------------------------------
    def present(self, teacher: Member, on: bool) -> None:
        """Turn a teacher's *Follow me* on (the followers show that tab) or off."""
        with self._lock:
            if on:
                self._presenter.member = teacher
                self._presenter.outcome = teacher.state.outcome
                self._presenter.iteration = int(teacher.gui.player.k)
                self._presenter.time = float(teacher.gui.player.t)
            elif self._presenter.member is teacher:
                self._presenter.member = None
        if on:
            for m in self.followers():
                self._submit(m, self._catch_up)
        self._tell()

    def followers(self) -> list[Member]:
        """The student tabs that follow now."""
        return [m for m in self.members("student") if m.following]

    def follow(self, member: Member, on: bool) -> None:
        """A student follows again (shown the teacher's view at once) or leaves."""
        member.following = on
        if on:
            self._submit(member, self._catch_up)
        self._tell()

    def _from_presenter(self, teacher: Member) -> bool:
        with self._lock:
            return self._presenter.member is teacher

    def teacher_result(self, teacher: Member, outcome: Outcome) -> None:
        """The presenting teacher's new result: adopted by every follower."""
        if not self._from_presenter(teacher) or outcome.shown is None:
            return
        with self._lock:
            self._presenter.outcome = outcome
        for m in self.followers():
            self._submit(m, lambda m: m.state.adopt(outcome))

    def teacher_iteration(self, teacher: Member, k: int) -> None:
        """The presenting teacher shows iteration ``k``."""
        if not self._from_presenter(teacher):
            return
        with self._lock:
            self._presenter.iteration = k
        for m in self.followers():
            self._submit(m, lambda m: _set(m.gui.player.iteration, k))

    def teacher_time(self, teacher: Member, t: float) -> None:
        """The presenting teacher's time within the iteration [s] (paused)."""
        if not self._from_presenter(teacher):
            return
        with self._lock:
            self._presenter.time = t
        for m in self.followers():
            self._submit(m, lambda m: None if m.gui.player.playing else _set(m.gui.player.time, t))

    def teacher_playing(self, teacher: Member, playing: bool) -> None:
        """The presenting teacher pressed Play or Pause."""
        if not self._from_presenter(teacher):
            return
        with self._lock:
            self._presenter.playing = playing
        for m in self.followers():
            self._submit(m, lambda m: m.gui.player.play() if playing else m.gui.player.pause())

    def teacher_camera(self, teacher: Member, position: Any, look_at: Any) -> None:
        """The presenting teacher moved the 3D view [m]."""
        if not self._from_presenter(teacher):
            return
        with self._lock:
            self._presenter.camera = (position, look_at)
        for m in self.followers():
            self._submit(m, lambda m: place_camera(m.client, position, look_at))

    def _catch_up(self, member: Member) -> None:
        """Show a follower the presenter's view as it is now."""
        with self._lock:
            p = self._presenter
            if p.member is None:
                return
            outcome, k, t, playing, camera = p.outcome, p.iteration, p.time, p.playing, p.camera
        if outcome is not None and outcome.shown is not None:
            member.state.adopt(outcome)
        _set(member.gui.player.iteration, k)
        if playing:
            member.gui.player.play()
        else:
            member.gui.player.pause()
            _set(member.gui.player.time, t)
        if camera is not None:
            place_camera(member.client, *camera)

    def _submit(self, member: Member, job: Callable[[Member], object]) -> None:
        def run() -> None:
            try:
                job(member)
            except Exception:  # a tab that went meanwhile
                log.debug("classroom update of client %d failed", member.client_id, exc_info=True)

        try:
            self._pool.submit(run)
        except RuntimeError:  # closed
            pass

    # -- hand out, collect ------------------------------------------------------------------
    def hand_out(self, teacher: Member) -> int:
        """Give the teacher's session on screen to every student tab; returns how many."""
        outcome = teacher.state.outcome
        if outcome is None or outcome.shown is None:
            return 0
        students = self.members("student")
        for m in students:
            self._submit(m, lambda m: m.state.adopt(outcome))
        return len(students)

    def collect(self, member: Member, name: str) -> HandIn:
        """A student hands in the session on their tab, under ``name``.

        Raises ValueError when the tab has no result yet or the name is empty."""
        name = " ".join(name.split())[:60]
        if not name:
            raise ValueError("your name: empty; allowed: 1 to 60 characters")
        result = member.state.result
        if result is None:
            raise ValueError("nothing to hand in yet: wait for the first result")
        with self._lock:
            number = len(self.hand_ins) + 1
            hand_in = HandIn(name=name, result=result, number=number)
            if self._save_hand_in is not None:
                try:
                    self._save_hand_in(f"hand-in {hand_in.title}", result)
                except Exception as exc:  # the class's list keeps it; the library did not
                    log.exception("a hand-in could not be saved in the library")
                    reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
                    hand_in = HandIn(name=name, result=result, number=number, unsaved=reason)
            self.hand_ins.append(hand_in)
        member.name = name
        self._tell()
        return hand_in

    # -- lock -------------------------------------------------------------------------------
    def set_lock(self, lock: str) -> None:
        """Let students change only what ``lock`` names (a key of :data:`LOCKS`)."""
        if lock not in LOCKS:
            raise ValueError(f"lock: {lock!r}; allowed: {', '.join(LOCKS)}")
        self.lock = lock
        for m in self.members("student"):
            self._submit(m, self._apply_lock)
        self._tell()

    def _permit(self, member: Member, changes: Mapping[str, Any]) -> str | None:
        if member.role != "student":
            return None
        message = lock_message(changes, self.lock)
        if message is None and member.following:
            member.following = False  # an edit of their own: they leave with their copy
            self._tell()
        return message

    def _apply_lock(self, member: Member) -> None:
        prefixes = LOCKS.get(self.lock)
        for control in member.gui.bindings.controls:
            try:
                keys = list(control.read())
            except Exception:
                continue
            disabled = not all(_allowed(k, prefixes) for k in keys)
            for handle in control.handles:
                handle.disabled = disabled


def _set(handle: Any, value: Any) -> None:
    if handle.value != value:
        handle.value = value


def place_camera(client: viser.ClientHandle, position: Any, look_at: Any) -> None:
    """Put a tab's 3D camera at ``position`` looking at ``look_at`` [m], in one message batch."""
    with client.atomic():
        client.camera.position = position
        client.camera.look_at = look_at
