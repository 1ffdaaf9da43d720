"""The *Classroom* tab of a teacher's or a student's dashboard (see
:mod:`~rehab_dashboard.dashboard.tabs.classroom`).

The teacher's tab: how many students are connected and how many follow, *Follow me*, *Hand out
my session*, what students may change, the hand-ins with a comparison of any two (or one with the
teacher's own session), a *Presenter layout* for the projector (larger text, the advanced tabs
hidden), and the students' address with its QR code. A student's tab: whether it follows, *Leave*
or *Follow the teacher*, and *Hand in* under the name they type.
"""

from __future__ import annotations

import html
import logging
from typing import Any

import segno
import viser

from rehab_dashboard.dashboard.panel.notices import Guard, Notifier
from rehab_dashboard.dashboard.tabs.classroom import LOCKS, Classroom, Member
from rehab_dashboard.library.compare import compare, format_comparison

__all__ = ["ADVANCED", "MINE", "PRESENTER_CSS", "ClassroomTab", "qr_svg_uri", "qr_terminal"]

log = logging.getLogger(__name__)

MINE = "my session"
"""How the teacher's own session is listed beside the hand-ins."""

ADVANCED = ("controller.", "fuzzy.", "sensing.", "robot.", "disturbance.")
"""The keys whose controls the presenter layout hides (the patient's and the session's stay)."""

PRESENTER_CSS = (
    "<style>:root{--mantine-font-size-xs:15px;--mantine-font-size-sm:17px;"
    "--mantine-font-size-md:19px}body{font-size:17px}</style>"
)
"""Larger text for a projector (viser's sidebar is styled by Mantine's font variables)."""


def qr_svg_uri(url: str) -> str:
    """A QR code of ``url`` as an SVG data URI."""
    return str(segno.make(url, error="m").svg_data_uri(scale=4, border=2))


def qr_terminal(url: str) -> str:
    """A QR code of ``url`` drawn with block characters, two rows a line, for a terminal (light
    modules drawn, so that it scans on a dark background)."""
    qr = segno.make(url, error="m")
    rows = [[bool(v) for v in row] for row in qr.matrix_iter(scale=1, border=2)]
    if len(rows) % 2:
        rows.append([False] * len(rows[0]))
    # light modules drawn, dark ones left blank: reads right on a terminal's dark background
    chars = {(True, True): "█", (True, False): "▀", (False, True): "▄", (False, False): " "}
    return "\n".join(
        "".join(chars[(not top, not bottom)] for top, bottom in zip(a, b, strict=True))
        for a, b in zip(rows[0::2], rows[1::2], strict=True)
    )


class ClassroomTab:
    """The *Classroom* tab of one member's sidebar.

    Args:
        classroom: The class every tab joins.
        member: This tab's place in it.
        tabs: The sidebar's tab group.
        notes: The browser tab's notification slot.
    """

    def __init__(
        self,
        classroom: Classroom,
        member: Member,
        tabs: viser.GuiTabGroupHandle,
        notes: Notifier,
    ) -> None:
        self.classroom = classroom
        self.member = member
        self.notes = notes
        self.guard = Guard(notes, name="classroom")
        """Runs every callback of the tab."""
        gui = member.client.gui
        self._hidden: list[Any] = []
        with tabs.add_tab("Classroom", viser.Icon.SCHOOL):
            self.counts = gui.add_markdown("")
            if member.role == "teacher":
                self._build_teacher(gui)
            else:
                self._build_student(gui)
        member.tab = self
        classroom.on_change(self.refresh, member)
        self.refresh()

    # -- the teacher's ----------------------------------------------------------------------
    def _build_teacher(self, gui: viser.GuiApi) -> None:
        c, m = self.classroom, self.member
        self.follow_me = gui.add_checkbox(
            "Follow me", initial_value=False, hint="students who follow see this tab, live"
        )
        self.hand_out = gui.add_button(
            "Hand out my session", hint="every student tab starts from the session on screen"
        )
        self.lock = gui.add_dropdown(
            "Students may change",
            tuple(LOCKS),
            initial_value=c.lock,
            hint="what students may edit on their tabs",
        )
        self.presenter = gui.add_checkbox(
            "Presenter layout", initial_value=False, hint="larger text, advanced tabs hidden"
        )
        self.presenter_css = gui.add_html("")
        with gui.add_folder("Hand-ins", expand_by_default=True):
            self.side_a = gui.add_dropdown("Compare", (MINE,), initial_value=MINE)
            self.side_b = gui.add_dropdown("with", (MINE,), initial_value=MINE)
            self.comparison = gui.add_html("")
        with gui.add_folder("Students join at", expand_by_default=True):
            url, qr = html.escape(c.student_url), qr_svg_uri(c.student_url)
            gui.add_html(
                f"<p style='font-size:12px;word-break:break-all'><code>{url}</code></p>"
                f"<img alt='QR code of the students\u2019 address' src='{qr}'"
                " style='width:100%;max-width:240px;image-rendering:pixelated'>"
            )
        on = self.guard.on_event
        self.follow_me.on_update(on(lambda: c.present(m, bool(self.follow_me.value))))
        self.hand_out.on_click(on(lambda: self._hand_out()))
        self.lock.on_update(on(lambda: c.set_lock(str(self.lock.value))))
        self.presenter.on_update(on(lambda: self._presenter_changed()))
        self.side_a.on_update(on(lambda: self._compare()))
        self.side_b.on_update(on(lambda: self._compare()))
        g = m.gui
        m.state.on_outcome(lambda outcome: c.teacher_result(m, outcome), first=True)
        g.player.iteration.on_update(on(lambda: c.teacher_iteration(m, int(g.player.k))))
        g.player.time.on_update(on(lambda: c.teacher_time(m, float(g.player.time.value))))
        g.player.buttons.on_click(
            on(lambda: c.teacher_playing(m, str(g.player.buttons.value) == "Play"))
        )
        camera = m.client.camera
        camera.on_update(
            self.guard.wrap(
                lambda cam: c.teacher_camera(m, tuple(cam.position), tuple(cam.look_at))
            )
        )

    def _hand_out(self) -> None:
        n = self.classroom.hand_out(self.member)
        self._notify("Handed out", f"the session on screen went to {n} student tab(s)", "blue")

    def _presenter_changed(self) -> None:
        on = bool(self.presenter.value)
        self.presenter_css.content = PRESENTER_CSS if on else ""
        for control in self.member.gui.bindings.controls:
            try:
                keys = list(control.read())
            except Exception:
                continue
            if keys and all(k.startswith(ADVANCED) for k in keys):
                for handle in control.handles:
                    handle.visible = not on

    def _compare(self) -> None:
        a, b = str(self.side_a.value), str(self.side_b.value)
        ra, rb = self._result(a), self._result(b)
        if ra is None or rb is None or a == b:
            self.comparison.content = "<p style='font-size:12px'>Pick two different sessions.</p>"
            return
        k = min(ra.config.session.iterations, rb.config.session.iterations)
        text = format_comparison(compare(a, ra, b, rb, iteration=k))
        self.comparison.content = (
            "<pre style='font-size:11px;white-space:pre-wrap'>" + html.escape(text) + "</pre>"
        )

    def _result(self, title: str) -> Any:
        if title == MINE:
            return self.member.state.result
        for hand_in in self.classroom.hand_ins:
            if hand_in.title == title:
                return hand_in.result
        return None

    # -- a student's ------------------------------------------------------------------------
    def _build_student(self, gui: viser.GuiApi) -> None:
        c, m = self.classroom, self.member
        self.follow = gui.add_button("Leave (edit my own copy)")
        self.your_name = gui.add_text("Your name", initial_value=m.name)
        self.hand_in = gui.add_button("Hand in this session")
        on = self.guard.on_event
        self.follow.on_click(on(lambda: c.follow(m, not m.following)))
        self.hand_in.on_click(on(lambda: self._hand_in()))

    def _hand_in(self) -> None:
        try:
            hand_in = self.classroom.collect(self.member, str(self.your_name.value))
        except ValueError as exc:
            self._notify("Not handed in", str(exc), "red")
            return
        if hand_in.unsaved is None:
            went = f"your session went to the teacher as {hand_in.title}"
            self._notify("Handed in", went, "blue")
        else:
            self._notify(
                "Handed in, not saved",
                f"your session went to the teacher as {hand_in.title}, but the teacher's library"
                f" could not keep it ({hand_in.unsaved}): it stays in the class's list until the"
                " server stops; keep a copy with the Sessions tab's Download session file",
                "yellow",
            )

    # -- both -------------------------------------------------------------------------------
    def refresh(self) -> None:
        """Show the counts, the lock and the hand-ins as they are now."""
        try:
            students, following = self.classroom.counts()
            presenting = self.classroom.presenting is not None
            if self.member.role == "teacher":
                self.counts.content = (
                    f"**{students}** student tab(s) connected, **{following}** following"
                    + ("" if presenting else " (Follow me is off)")
                )
                unsaved = [h for h in self.classroom.hand_ins if h.unsaved is not None]
                if unsaved:  # said where the teacher looks: kept in the list, not the library
                    self.counts.content += (
                        f"  \n{len(unsaved)} hand-in(s) not kept in the library"
                        f" (last: {unsaved[-1].unsaved}); they stay listed until the server stops"
                    )
                titles = (MINE, *(h.title for h in self.classroom.hand_ins))
                for dropdown in (self.side_a, self.side_b):
                    if tuple(dropdown.options) != titles:
                        dropdown.options = titles
                if str(self.lock.value) != self.classroom.lock:
                    self.lock.value = self.classroom.lock  # type: ignore[misc]
            else:
                m = self.member
                if m.following and presenting:
                    state = "You follow the teacher's screen."
                elif m.following:
                    state = "You will follow the teacher's screen when they share it."
                else:
                    state = "You edit your own copy."
                lock = self.classroom.lock
                note = "" if lock == "everything" else f" You may change {lock}."
                self.counts.content = state + note
                label = "Leave (edit my own copy)" if m.following else "Follow the teacher"
                if self.follow.label != label:
                    self.follow.label = label
        except Exception:  # a tab that went
            log.debug("classroom tab refresh failed", exc_info=True)

    def _notify(self, title: str, body: str, colour: str) -> None:
        self.notes.say(title, body, colour)  # the browser tab's one notification slot
