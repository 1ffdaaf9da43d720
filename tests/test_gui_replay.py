"""A recording in the player, on a real dashboard server: the imported sample is loaded from the
Sessions tab, stepped with the iteration slider and compared, and what a person reads (the
status line, the headings, the chart data, the card, the 3D pose) is the recording's."""

from __future__ import annotations

import functools
import html
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

from rehab_dashboard.core.config import Config
from rehab_dashboard.core.simulation import run_session
from rehab_dashboard.dashboard.app import Dashboard
from rehab_dashboard.dashboard.panel.status import status_html
from rehab_dashboard.dashboard.tabs.sessions import SessionsTab, add_sessions_tab
from rehab_dashboard.dashboard.tabs.sessions_store import LibrarySettings
from rehab_dashboard.dashboard.tabs.sessions_view import CURRENT, option
from rehab_dashboard.library.importer import write_recording_csv
from rehab_dashboard.library.replay import RECORDED, RecordedResult
from rehab_dashboard.library.scenarios import scenario_config
from rehab_dashboard.library.store import ENV_STORE

SAMPLE = Path(__file__).resolve().parents[1] / "examples" / "clinic-sample.csv"
STATUS = (
    "recording 'clinic-sample': 12 repetitions from clinic-sample.csv, played as recorded "
    "(no controller was simulated)"
)


@pytest.fixture(autouse=True)
def _private_default_library(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(ENV_STORE, str(tmp_path / "default.sqlite3"))


@pytest.fixture
def dashboard(warmed: Config, tmp_path: Path) -> Iterator[Dashboard]:
    """The dashboard of ``conftest.py`` with the Sessions tab, on a library of this test's."""
    settings = LibrarySettings(tmp_path / "library.sqlite3")
    add = functools.partial(add_sessions_tab, settings=settings)
    d = Dashboard(warmed, port=0, extensions=[add], plotly_after_s=0.0)
    yield d
    d.stop()


def _unreduced(data: tuple[np.ndarray, ...]) -> list[np.ndarray]:
    """A trace chart's series without the cursor's two inserted samples."""
    keep = np.isnan(data[-1])
    return [np.asarray(a)[keep] for a in data[:-1]]


def test_the_sample_plays_steps_and_compares(
    connect: Callable[[], tuple[object, object]], tmp_path: Path, wait_until: Callable
) -> None:
    _, session = connect()
    gui = session.gui  # type: ignore[attr-defined]
    tab = next(e for e in gui.extensions if isinstance(e, SessionsTab))
    simulated = tab.save_current()  # the preset on screen (paper-variable-force)
    other = run_session(scenario_config("recovering-patient").with_overrides({"session.seed": 3}))
    log = write_recording_csv(other.ilic, tmp_path / "other.csv")
    tab.files.upload_csv_log("other.csv", log.read_bytes())
    tab.files.upload_csv_log("clinic-sample.csv", SAMPLE.read_bytes())  # what the upload does
    row = next(e for e in tab.entries if e.name == "clinic-sample")
    assert tab.pick.value == option(row)
    tab.load_button.value = True  # a click on *Load into dashboard*
    shown = wait_until(lambda: isinstance(gui.shown, RecordedResult) and gui.shown)
    reps = shown.saved.recording.repetitions

    # what a person reads: a recording, never a controller
    assert gui.status_text == status_html(STATUS, "done")
    assert tab.notifications[-1] == (
        "Loaded",
        "'clinic-sample' is in the player: a recording of 12 repetitions.",
    )
    assert "recording clinic-sample" in gui.config_note.content
    assert gui.player.iteration.max == 12 and not gui.player.iteration.disabled
    assert gui.show.disabled  # Controller ▸ Show has no controllers to pick from
    assert gui.plots.heading_text == "recording 'clinic-sample': repetition k = 1 of 12"
    f_chart = gui.plots.charts["F"]
    assert f_chart.title == "recording: interaction torque F; target F_kd - - · joint 1 (shoulder)"
    assert [s["label"] for s in f_chart.series] == ["t [s]", "recorded", "F_kd in the file", "now"]
    assert not gui.plots.charts["tau"].visible  # a log has no robot torque τ
    assert all(gui.plots.charts[c].visible for c in ("F", "pos", "speed"))
    heading = gui.plots.convergence_heading.content
    assert "the recording&#x27;s evaluation over its repetitions" in heading
    assert "ILIC" not in heading and "traditional" not in heading
    x, f, fkd = _unreduced(f_chart.data)
    np.testing.assert_array_equal(x, reps[0].t)
    np.testing.assert_array_equal(f, reps[0].F[:, 0])
    np.testing.assert_array_equal(fkd, reps[0].Fkd[:, 0])

    # the slider steps the repetitions: plots, card, 3D view
    for k in (5, 12):
        gui.player.iteration.value = k  # as a drag ends
        rep, m = reps[k - 1], shown.runs[RECORDED].iterations[k - 1].metrics
        assert gui.plots.heading_text == f"recording 'clinic-sample': repetition k = {k} of 12"
        x, f, fkd = _unreduced(gui.plots.charts["F"].data)
        np.testing.assert_array_equal(f, rep.F[:, 0])
        np.testing.assert_array_equal(fkd, rep.Fkd[:, 0])
        card = html.unescape(gui.summary.content)
        assert f"Repetition {k} of 12 · recording 'clinic-sample'" in card
        assert f">{m.ttr:.3f}</td>" in card and f">{m.target_amplitude:.3f}</td>" in card
        np.testing.assert_array_equal(gui.scene.motion.q, rep.q)
        np.testing.assert_array_equal(gui.scene.motion.F, rep.F)
        gui.player.time.value = 0.5  # the scrubber: the arm at the recorded q of t = 0.5 s
        i = int(np.argmin(np.abs(rep.t - 0.5)))
        assert gui.scene.q == (float(rep.q[i, 0]), float(rep.q[i, 1]))
    eps = next(h for p, h in gui.plots.convergence.items() if h.title.startswith("target change"))
    k_axis, values = np.asarray(eps.data[0]), np.asarray(eps.data[1])
    at = [int(np.flatnonzero(k_axis == k)[0]) for k in range(1, 13)]
    np.testing.assert_array_equal(values[at], shown.runs[RECORDED].metric("epsilon"))

    # compared with a simulated session, then with another recording
    tab.compare_a.value = CURRENT
    tab.compare_with.value = option(simulated)
    tab.iteration.value = 8
    tab.compare_button.value = True
    cmp = tab.comparing.comparison
    assert cmp is not None and cmp.a_label == "current: recording clinic-sample"
    assert [(p.a_run, p.b_run) for p in cmp.pairs] == [(RECORDED, "ilic")]
    assert "A: current: recording clinic-sample (solid) against B: " in html.unescape(
        tab.comparing.diff.content
    )
    second = next(e for e in tab.entries if e.name == "other")
    tab.compare_with.value = option(second)
    tab.compare_button.value = True
    assert [(p.a_run, p.b_run) for p in tab.comparing.comparison.pairs] == [(RECORDED, RECORDED)]
    np.testing.assert_array_equal(
        tab.comparing.comparison.pairs[0].trace_b.F, other.ilic.iterations[7].trace.F
    )
    assert tab.save_current().kind == "recording"  # saved as what it is, not as a simulation

    # an edit simulates again: the controllers come back, and the status says so
    session.state.edit({"controller.kp": 11.0})  # type: ignore[attr-defined]
    wait_until(lambda: gui.shown is not None and "ilic" in gui.shown.runs)
    wait_until(lambda: "done in" in gui.status_text)  # written after the plots of the result
    assert not gui.show.disabled
    assert gui.plots.charts["tau"].visible
    assert gui.plots.heading_text.startswith("iteration k = ")


def test_a_recording_of_long_repetitions_plays_each_whole(
    connect: Callable[[], tuple[object, object]], wait_until: Callable
) -> None:
    """A log of 2 s repetitions plays 2 s of each (the time slider, the wrap, the arm), and a
    simulated session afterwards plays its 1 s again."""
    _, session = connect()
    gui = session.gui  # type: ignore[attr-defined]
    tab = next(e for e in gui.extensions if isinstance(e, SessionsTab))
    lines = SAMPLE.read_text(encoding="utf-8").splitlines()
    slow = [lines[0]]
    for line in lines[1:]:  # the same samples at half the rate: every repetition lasts 2 s
        t, rest = line.split(",", 1)
        slow.append(f"{2 * float(t):.2f},{rest}")
    tab.files.upload_csv_log("slow.csv", "\n".join(slow).encode("utf-8"))
    row = next(e for e in tab.entries if e.name == "slow")
    tab.pick.value = option(row)
    tab.load_button.value = True
    shown = wait_until(lambda: isinstance(gui.shown, RecordedResult) and gui.shown)
    assert shown.period == pytest.approx(2.0)
    assert gui.player.period == pytest.approx(2.0) and gui.player.time.max == 2.0
    gui.player.time.value = 1.5  # a person drags the time slider into the second second
    wait_until(lambda: gui.player.t == 1.5)
    trace = shown.runs[RECORDED].iterations[0].trace
    assert trace.t[-1] - trace.t[0] > 1.9  # the arm has samples there to show
    session.state.load(scenario_config("paper-variable-force"))  # type: ignore[attr-defined]
    wait_until(lambda: not isinstance(gui.shown, RecordedResult) and gui.player.period == 1.0)
    assert gui.player.time.max == 1.0 and gui.player.t <= 1.0


def test_a_reloaded_tab_finds_its_recording_in_the_player(
    dashboard: Dashboard, wait_until: Callable
) -> None:
    """The tab's address after a reload (a new viser client) plays the recording it had, at the
    repetition it was on; an edit since would have made it a simulation again."""
    from conftest import WireClient

    url = "ws" + dashboard.url.removeprefix("http") + "t/" + "r" * 22

    def open_tab() -> tuple[WireClient, object]:
        before = set(dashboard.sessions)
        client = WireClient(url)
        new = wait_until(lambda: set(dashboard.sessions) - before, timeout=30.0)
        session = dashboard.sessions[min(new)]
        assert session.state.wait_idle(30.0)
        wait_until(lambda: session.gui.shown is not None)
        return client, session

    client, first = open_tab()
    gui = first.gui  # type: ignore[attr-defined]
    tab = next(e for e in gui.extensions if isinstance(e, SessionsTab))
    tab.files.upload_csv_log("clinic-sample.csv", SAMPLE.read_bytes())
    tab.pick.value = option(next(e for e in tab.entries if e.name == "clinic-sample"))
    tab.load_button.value = True
    wait_until(lambda: isinstance(gui.shown, RecordedResult))
    gui.player.iteration.value = 7
    client.close()
    wait_until(lambda: first.client.client_id not in dashboard.sessions, timeout=15.0)  # type: ignore[attr-defined]
    again_client, again = open_tab()
    try:
        shown = again.gui.shown  # type: ignore[attr-defined]
        assert isinstance(shown, RecordedResult) and shown.name == "clinic-sample"
        assert again.gui.player.k == 7  # type: ignore[attr-defined]
        status = html.unescape(again.gui.status_text)  # type: ignore[attr-defined]
        assert "recording 'clinic-sample': 12 repetitions" in status
    finally:
        again_client.close()


def test_a_recording_loaded_while_the_figures_are_added_does_not_deadlock(
    warmed: Config, tmp_path: Path
) -> None:
    """The late plotly figures are added while a Sessions-tab callback (holding its tab's lock)
    puts a recording on screen (which needs the sidebar's lock): neither waits for the other.
    The adders once ran under the sidebar's lock and took the tab's: the two hung for good."""
    import threading

    from conftest import WireClient, wait_until

    from rehab_dashboard.library.replay import play_recording

    settings = LibrarySettings(tmp_path / "library.sqlite3")
    add = functools.partial(add_sessions_tab, settings=settings)
    d = Dashboard(warmed, port=0, extensions=[add], plotly_after_s=60.0)  # added when asked
    client = WireClient(d.ws_url)
    try:
        session = wait_until(lambda: next(iter(d.sessions.values()), None), timeout=30.0)
        assert session.state.wait_idle(30.0)
        gui = session.gui
        tab = next(e for e in gui.extensions if isinstance(e, SessionsTab))
        tab.files.upload_csv_log("clinic-sample.csv", SAMPLE.read_bytes())
        saved = tab.library.need().load(next(e.id for e in tab.entries))
        shown = play_recording(saved)
        assert not gui.later.done
        with tab._lock:  # a Sessions-tab callback is running
            adding = threading.Thread(target=gui.later.run, daemon=True)
            adding.start()
            time.sleep(0.3)  # the adders start and reach the Sessions tab's
            showing = threading.Thread(
                target=session.state.show, args=(shown, shown.status_line()), daemon=True
            )
            showing.start()
            showing.join(10.0)
            assert not showing.is_alive(), "putting the recording on screen waited for good"
        adding.join(10.0)
        assert not adding.is_alive() and gui.later.done
        assert isinstance(gui.shown, RecordedResult)
    finally:
        client.close()
        d.stop()
