"""``benchmarks/bench_load.py`` measures something real: run briefly (three student tabs, a teacher,
two edits each) against ``serve --classroom`` in a subprocess, it reports latencies for every
phase, every edit's result found, and no cross-talk.

Figures here are never compared with a speed target (that is the benchmark's job, on a quiet
machine); what is checked is that the benchmark found the fields, sent edits the server took,
and saw their results come back on every tab.
"""

from __future__ import annotations

import html
import importlib.util
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

from rehab_dashboard.dashboard.panel.bindings import add_number, format_value
from rehab_dashboard.dashboard.panel.summary import config_line
from rehab_dashboard.library.scenarios import scenario_config

ROOT = Path(__file__).resolve().parents[1]
CLIENTS, EDITS = 3, 2


def _bench() -> ModuleType:
    spec = importlib.util.spec_from_file_location("bench_load", ROOT / "benchmarks/bench_load.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("bench_load", module)  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_it_reads_the_result_line_the_dashboard_writes() -> None:
    """The line under the status is how the benchmark knows whose result it received."""
    bench = _bench()
    base = scenario_config("paper-variable-force")

    def shown(overrides: dict[str, object]) -> str:
        content = config_line(base.with_overrides(overrides), base)
        return html.unescape(re.sub(r"<[^>]+>", "", content))

    assert bench.note_edits(shown({})) == {}
    assert bench.note_edits(shown({"controller.kp": 10.2})) == {"controller.kp": "10.2"}
    two = shown({"controller.kp": 10.2, "limb.damping": 0.51})
    assert bench.edits_are(two, {"controller.kp": "10.2", "limb.damping": "0.51"})
    assert not bench.edits_are(two, {"controller.kp": "10.2"})
    assert not bench.edits_are(shown({"controller.kp": 10.4}), {"controller.kp": "10.2"})


def test_it_finds_a_number_field_by_the_key_its_hint_names() -> None:
    bench = _bench()

    class Gui:  # add_number's call of viser's add_text, its arguments kept
        def add_text(self, label: str, *, initial_value: str, hint: str) -> dict[str, str]:
            return {"label": label, "value": initial_value, "hint": hint}

    base = scenario_config("paper-variable-force")
    made = add_number(Gui(), "controller.kp", base)  # type: ignore[arg-type]
    match = bench._KEY.search(made["hint"])
    assert match is not None
    assert (match["key"], float(match["lo"]), float(match["hi"])) == ("controller.kp", 0.0, 10000.0)
    assert made["value"] == format_value(base.controller.kp) == "10"


@pytest.fixture(scope="module")
def measured() -> dict[str, object]:
    cmd = [sys.executable, str(ROOT / "benchmarks" / "bench_load.py"), "--json"]
    cmd += ["--clients", str(CLIENTS), "--edits", str(EDITS), "--follow-edits", str(EDITS)]
    cmd += ["--think", "0.5"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env, cwd=ROOT)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-3000:]
    return dict(json.loads(done.stdout))


def test_it_prints_the_keys_the_targets_are_read_from(measured: dict[str, object]) -> None:
    keys = ("p95_edit_ms", "p95_follow_ms", "alone_p95_ms", "cross_talk")
    assert set(keys) | {"rss_mb_before", "rss_mb_after"} <= set(measured)


@pytest.mark.parametrize("key", ["alone_p95_ms", "p95_edit_ms", "p95_follow_ms", "teacher_p95_ms"])
def test_every_phase_measured_a_latency(measured: dict[str, object], key: str) -> None:
    value = float(measured[key])  # type: ignore[arg-type]
    assert math.isfinite(value) and 0 < value < 30_000, f"{key} = {value}"


def test_every_edit_got_its_own_result_on_every_tab(measured: dict[str, object]) -> None:
    assert measured["failures"] == []
    assert measured["edits_measured"] == CLIENTS * EDITS
    assert (measured["follow_edits_measured"], measured["follow_missed"]) == (EDITS, 0)
    assert measured["cross_talk"] == 0
    assert (measured["foreign_updates"], measured["wrong_results"]) == (0, 0)


def test_it_read_the_servers_memory(measured: dict[str, object]) -> None:
    before, peak = float(measured["rss_mb_before"]), float(measured["rss_mb_peak"])  # type: ignore[arg-type]
    after = float(measured["rss_mb_after"])  # type: ignore[arg-type]
    assert 50 < before <= peak and 50 < after <= peak, (before, peak, after)
    assert int(measured["threads_peak"]) > int(measured["threads_before"])  # type: ignore[call-overload]
