"""One evaluation of a recording: the command line, the Python API, the dashboard and the reports
judge ``examples/clinic-sample.csv`` by its own target and give the same numbers."""

from __future__ import annotations

import html
import json
import re
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import viser

import rehab_dashboard as rd
from rehab_dashboard.cli.main import main
from rehab_dashboard.dashboard.session import SessionState
from rehab_dashboard.dashboard.tabs.sessions import SessionsTab, add_sessions_tab
from rehab_dashboard.dashboard.tabs.sessions_store import LibrarySettings
from rehab_dashboard.library.importer import (
    RECORDED,
    import_csv,
    next_target,
    parse_recording,
    recorded_target,
)
from rehab_dashboard.library.store import ENV_STORE

SAMPLE = Path(__file__).resolve().parents[1] / "examples" / "clinic-sample.csv"


@pytest.fixture(autouse=True)
def _private_default_library(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(ENV_STORE, str(tmp_path / "default.sqlite3"))


@pytest.fixture
def tab(tmp_path: Path) -> Iterator[SessionsTab]:
    """A Sessions tab on a real server, whose own settings are a sinusoidal 1 N·m target."""
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    state = SessionState(rd.make_config("paper-variable-force"))
    settings = LibrarySettings(tmp_path / "lib.sqlite3")
    try:
        assert state.wait_idle(30)
        group = server.gui.add_tab_group()
        yield add_sessions_tab(server, state, group, settings=settings)  # type: ignore[arg-type]
    finally:
        state.close()
        server.stop()


def _numbers(result: rd.SessionResult) -> list[tuple[float, float, float, float]]:
    """(TTR, F̄, ε, next target) of every repetition."""
    return [
        (m.ttr, m.mean_force, m.epsilon, m.target_amplitude * (1 + m.epsilon))
        for m in result.runs[RECORDED].metrics
    ]


def _report_rows(page: str) -> list[tuple[str, ...]]:
    """The recovery table of a report as a person reads it: TTR, F̄, ε applied, next target."""
    table = page[page.index("<th>iteration k</th>") :]
    table = table[: table.index("</table>")]
    rows = re.findall(r"<tr><td>(\d+)</td>(.*?)</tr>", table)
    out = []
    for _k, cells in rows:
        values = [html.unescape(c) for c in re.findall(r"<td>(.*?)</td>", cells)]
        out.append((values[0], values[1], values[5], values[7]))
    return out


def _printed(numbers: list[tuple[float, float, float, float]]) -> list[tuple[str, ...]]:
    return [(f"{a:.4f}", f"{b:.4f}", f"{c:+.3f}", f"{d:.3f}") for a, b, c, d in numbers]


def test_the_sample_gets_one_verdict_in_all_four_places(
    tab: SessionsTab,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # 1. the Python API
    saved, result = rd.import_recording(SAMPLE)
    api = _numbers(result)
    # 2. the command line (its default scenario, recovering-patient, has a constant 2 N·m target)
    report = tmp_path / "cli.html"
    code = main(["import", str(SAMPLE), "--json", "--no-save", "--report", str(report)])
    assert code == 0
    doc = json.loads(capsys.readouterr().out)
    cli = [
        (r["ttr"], r["mean_force"], r["epsilon"], r["target_amplitude"] * (1 + r["epsilon"]))
        for r in doc["repetitions"]
    ]
    assert doc["next_target"] == next_target(result)
    # 3. the dashboard, whose own target is sinusoidal 1 N·m: the file's target judges it
    assert tab.state.config.exercise.target == "sinusoidal"
    row = tab.files.import_csv(SAMPLE.name, SAMPLE.read_bytes())
    stored = tab.library.need().load(row.id)
    dashboard = _numbers(stored.result())
    assert cli == api == dashboard  # bit for bit
    assert len(api) == 12
    # what a person reads on screen says where the target came from and the same next target
    said = tab.notifications[-1][1]
    assert said == (
        "'clinic-sample': 12 repetitions; target from the file's Fkd1/Fkd2 columns: constant, "
        f"2.000–3.000 N·m (nominal 2.000 N·m, the first repetition's); judged by the default "
        f"rule table; next target {next_target(result):.3f} N·m."
    )
    assert html.escape(said) in tab.csv_import.said.content
    # 4. the reports: the command line's and the dashboard's download read the same numbers
    sent: list[tuple[str, bytes]] = []
    monkeypatch.setattr(
        tab.client, "send_file_download", lambda name, content, **_: sent.append((name, content))
    )
    tab.actions.send_saved_report(row.id)
    pages = [report.read_text(encoding="utf-8"), sent[-1][1].decode("utf-8")]
    for page in pages:
        assert _report_rows(page) == _printed(api)
        meta = html.unescape(page)
        assert "target from the file's Fkd1/Fkd2 columns: constant" in meta
        assert "fuzzy adaptation" not in meta and "sinusoidal, 1 N·m" not in meta
    assert next_target(result) == pytest.approx(3.0)
    assert saved.config.exercise.target == "constant"
    assert saved.config.exercise.amplitude == 2.0


def test_each_repetition_is_judged_at_the_amplitude_it_ran_at() -> None:
    saved, result = rd.import_recording(SAMPLE)
    assert saved.recording is not None
    found = recorded_target(saved.recording, saved.config)
    assert found.profile == "constant" and found.nominal == 2.0
    for rep, m, a in zip(saved.recording.repetitions, result.runs[RECORDED].metrics,
                         found.amplitudes or (), strict=True):  # fmt: skip
        assert m.target_amplitude == a == float(np.median(rep.Fkd))
    # a tab or config with another target changes nothing
    for cfg in (rd.make_config("paper-variable-force"), rd.make_config("paper-constant-force")):
        _, other = import_csv(SAMPLE, cfg)
        assert _numbers(other) == _numbers(result)


def test_a_sinusoidal_target_is_read_from_the_file() -> None:
    t = np.arange(100) * 0.01
    rows = ["t,q1,q2,F1,F2,Fkd1,Fkd2,rep"]
    for k, a in ((1, 1.0), (2, 1.25)):
        s = np.sin(2 * np.pi * t)
        rows += [f"{float(x)!r},{v},{1 - v},{a * v},{a * v},{a * v},{a * v},{k}"
                 for x, v in zip(t, s, strict=True)]  # fmt: skip
    rec = parse_recording("\n".join(rows).encode(), source="s.csv")
    found = recorded_target(rec, rd.make_config("paper-constant-force"))
    assert found.profile == "sinusoidal"
    assert found.amplitudes == pytest.approx((1.0, 1.25), abs=1e-12)
    assert found.describe() == (
        "target from the file's Fkd1/Fkd2 columns: sinusoidal, 1.000–1.250 N·m "
        "(nominal 1.000 N·m, the first repetition's)"
    )


def test_a_target_of_zero_is_refused_in_one_line() -> None:
    rows = ["t,q1,q2,F1,F2,Fkd1,Fkd2"] + [f"{i / 100!r},0,1,0.5,0.5,0,0" for i in range(20)]
    rec = parse_recording("\n".join(rows).encode(), source="z.csv")
    with pytest.raises(rd.ConfigError) as info:
        recorded_target(rec, rd.make_config())
    assert str(info.value) == (
        "z.csv: line 2: Fkd1/Fkd2 of repetition 1 give a target amplitude of 0 N·m; "
        "allowed: a positive target"
    )


def test_the_dashboard_takes_a_stated_target_for_a_log_without_one(
    tab: SessionsTab, tmp_path: Path
) -> None:
    lines = SAMPLE.read_text(encoding="utf-8").splitlines()
    keep = [i for i, h in enumerate(lines[0].split(",")) if not h.startswith("Fkd")]
    bare = "\n".join(",".join(line.split(",")[i] for i in keep) for line in lines) + "\n"
    tab.files.upload_csv_log("bare.csv", bare.encode())
    title, body = tab.notifications[-1]
    assert title == "Not done"
    assert body.endswith("amplitude [N·m]: choose it in *Target of a log* and import again")
    assert tab.entries == []
    tab.csv_import.target.value = "constant"
    tab.csv_import.amplitude.value = 2.0
    row = tab.files.import_csv("bare.csv", bare.encode())
    path = tmp_path / "bare.csv"
    path.write_text(bare, encoding="utf-8")
    _, api = rd.import_recording(path, target="constant", amplitude=2.0)
    assert _numbers(tab.library.need().load(row.id).result()) == _numbers(api)
    assert "target stated for this log" in tab.notifications[-1][1]


def test_the_sessions_tab_fits_a_twin_to_a_saved_recording_and_opens_it(
    tab: SessionsTab,
) -> None:
    row = tab.files.import_csv(SAMPLE.name, SAMPLE.read_bytes())
    tab.refresh(select=row.id)
    tab.twin.per_repetition.value = True
    tab.twin.fit_button.value = True  # what a click does
    assert tab.notifications[-1][0] == "Twin fitted", tab.notifications[-1]
    fit = rd.fit_twin(SAMPLE, per_repetition=True, config=tab.state.config)
    shown = re.findall(r"<td class='rehab-twin-value'>(.*?)</td>", tab.twin.table.content)
    assert shown == [f"{e.value:.4g}" for e in fit.stats.estimates]
    assert html.escape(fit.bursts[0].describe()) in tab.twin.table.content
    assert tab.twin.plot is not None and not tab.twin.open_button.disabled
    tab.twin.open_button.value = True
    limb = tab.state.config.limb
    assert (limb.recovery, limb.recovery_end, limb.spasm_iteration) == (
        fit.config.limb.recovery,
        fit.config.limb.recovery_end,
        8,
    )
    assert tab.name.value == "twin of clinic-sample"
    # a simulated session is refused in one notification, nothing changes
    tab.save_current()
    tab.twin.fit_button.value = True
    assert tab.notifications[-1][0] == "Not done"
    assert "is a simulated session: pick a recording" in tab.notifications[-1][1]
