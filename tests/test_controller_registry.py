"""The controller registry is the one source of what the package says and does per controller.

Adding a controller touches its module, its registry entry and its kernel branch, nothing else:
the source of every other module is read (ast) and may not name a registered controller, neither
by its key (``"ilic"``, ``result.impedance``, the kernel's code ``ILIC``) nor by a label a person
reads (``ILIC``, ``traditional control``). The exceptions are listed below with their reasons.
Then the labels of the registry are changed (and only they): the summary card, the verdict and
the command line say the new ones, which proves they read them from the registry.
"""

from __future__ import annotations

import ast
import dataclasses
import html
import re
from pathlib import Path

import pytest

from rehab_dashboard.cli.main import main
from rehab_dashboard.core.controllers import (
    BASELINE,
    CONTROLLER_SPECS,
    CONTROLLERS,
    LEARNER,
    ControllerSpec,
    registry,
)
from rehab_dashboard.core.simulation import SessionResult, run_session
from rehab_dashboard.dashboard.panel.summary import summary_html
from rehab_dashboard.library.scenarios import scenario_config
from rehab_dashboard.reporting.verdict import verdict

PACKAGE = Path(__file__).resolve().parents[1] / "rehab_dashboard"

EXEMPT = {
    "core/controllers/": "the controllers and their registry",
    "core/kernel.py": "the kernel's branch of each controller (its code and its learning memory)",
    "core/lanes.py": "the kernel's branch of each controller, for runs side by side",
    "core/sample.py": "one sample's command: the kernel's branch of each controller",
    "core/iterations.py": "the kernel's side of a session: which controller keeps a memory",
    "reporting/reproduce/": "judges the paper's claims about ILIC and traditional impedance "
    "control, which name them",
    "reporting/report_paper.py": "the paper's figures of ILIC and traditional impedance control",
}
"""Modules that may name a controller in any way (paths under ``rehab_dashboard/``)."""
SHORTCUTS = {"core/results.py": "result.ilic and result.impedance, the documented shortcuts"}
"""Modules that may name a controller's key only inside a function of the same name."""
PROSE = {"core/config/": "a parameter's label and description say which controller reads it"}
"""Modules whose text may name a controller by its label (never by its key)."""


def _words(specs: dict[str, ControllerSpec]) -> re.Pattern[str]:
    labels = {w for s in specs.values() for w in (s.display_name, s.prose)}
    return re.compile(r"\b(" + "|".join(sorted(map(re.escape, labels))) + r")\b", re.IGNORECASE)


def names_of_controllers(
    source: str,
    specs: dict[str, ControllerSpec],
    *,
    prose: bool = False,
    shortcuts: bool = False,
) -> list[str]:
    """``["line: what", ...]`` where ``source`` names a controller of ``specs``: a string that is
    its key, a label inside a string (unless ``prose``), an attribute ``.key``, an import of its
    kernel code (``KEY``) or of its module. Docstrings are not read; with ``shortcuts``, a
    function named after a key may use that key."""
    keys, words = set(specs), _words(specs)
    tree = ast.parse(source)
    docs = {
        id(n.value)
        for n in ast.walk(tree)
        if isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant)
    }
    allowed: set[int] = set()
    if shortcuts:
        for fn in ast.walk(tree):
            if isinstance(fn, ast.FunctionDef) and fn.name in keys:
                allowed |= {id(c) for c in ast.walk(fn) if getattr(c, "value", None) == fn.name}
    found = []
    for node in ast.walk(tree):
        line = getattr(node, "lineno", 0)
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docs:
            if node.value in keys:
                if id(node) not in allowed:
                    found.append(f"{line}: the key {node.value!r}")
            elif not prose and (m := words.search(node.value)):
                found.append(f"{line}: the label {m.group(0)!r} in {node.value[:60]!r}")
        elif isinstance(node, ast.Attribute) and node.attr in keys:
            found.append(f"{line}: the attribute .{node.attr}")
        elif isinstance(node, ast.ImportFrom):
            parts = set((node.module or "").split("."))
            for alias in node.names:
                if alias.name in {k.upper() for k in keys} or {alias.name, *parts} & keys:
                    found.append(f"{line}: the import of {alias.name} from {node.module}")
    return sorted(found, key=lambda s: int(s.split(":")[0]))


def _under(rel: str, table: dict[str, str]) -> bool:
    return any(rel == k or (k.endswith("/") and rel.startswith(k)) for k in table)


def test_no_module_outside_the_registry_names_a_controller() -> None:
    bad = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE).as_posix()
        if _under(rel, EXEMPT):
            continue
        hits = names_of_controllers(
            path.read_text(encoding="utf-8"),
            CONTROLLER_SPECS,
            prose=_under(rel, PROSE),
            shortcuts=_under(rel, SHORTCUTS),
        )
        bad += [f"rehab_dashboard/{rel}:{h}" for h in hits]
    assert not bad, "name the controllers through the registry:\n" + "\n".join(bad)
    for table in (EXEMPT, SHORTCUTS, PROSE):  # no stale exception
        for rel in table:
            assert (PACKAGE / rel).exists(), rel


def test_the_reading_finds_every_way_of_naming_a_controller() -> None:
    source = '''
"""ILIC and traditional control in a docstring are fine."""
from rehab_dashboard.core.controllers import ILIC
from rehab_dashboard.core.controllers.impedance import impedance_torque

def ilic(runs):
    """Docs."""
    return runs["ilic"]

def f(result, run_name):
    a = result.runs["impedance"]
    b = result.ilic
    c = f"{run_name('ilic')} torque error"
    d = "Against traditional control: "
    e = "the ILIC law"
    g = "impedance coefficient"  # a word, not the key
    return a, b, c, d, e, g
'''
    found = names_of_controllers(source, CONTROLLER_SPECS)
    assert [h.split(":")[0] for h in found] == ["3", "4", "8", "11", "12", "13", "14", "15"]
    shortcut = names_of_controllers(source, CONTROLLER_SPECS, shortcuts=True)
    assert "8: the key 'ilic'" not in shortcut and "11: the key 'impedance'" in shortcut
    prose = names_of_controllers(source, CONTROLLER_SPECS, prose=True)
    assert [h.split(":")[0] for h in prose] == ["3", "4", "8", "11", "12", "13"]
    new = {"pd": dataclasses.replace(CONTROLLER_SPECS[BASELINE], name="pd", display_name="PD")}
    assert names_of_controllers("x = 'pd'\ny = 'a PD law'\nz = r.pd\n", new) == [
        "1: the key 'pd'",
        "2: the label 'PD' in 'a PD law'",
        "3: the attribute .pd",
    ]


def test_the_registry_refuses_an_inconsistent_set() -> None:
    base, learner = CONTROLLER_SPECS[BASELINE], CONTROLLER_SPECS[LEARNER]
    assert list(registry(learner, base)) == [LEARNER, BASELINE]
    with pytest.raises(ValueError, match="exactly one baseline"):
        registry(learner, dataclasses.replace(base, baseline=False))
    with pytest.raises(ValueError, match="exactly one baseline"):
        registry(dataclasses.replace(learner, baseline=True), base)
    with pytest.raises(ValueError, match="at least one must learn"):
        registry(base)
    with pytest.raises(ValueError, match="code 0 is taken"):
        registry(learner, dataclasses.replace(base, code=learner.code))
    with pytest.raises(ValueError, match="is taken"):
        registry(learner, dataclasses.replace(base, name=learner.name))
    assert sum(s.baseline for s in CONTROLLER_SPECS.values()) == 1
    assert CONTROLLERS == tuple(CONTROLLER_SPECS)


# -- the labels come from the registry ---------------------------------------------------------


@pytest.fixture(scope="module")
def session() -> SessionResult:
    cfg = scenario_config("recovering-patient").with_overrides({"session.iterations": 2})
    return run_session(cfg, CONTROLLERS)


def _relabel(monkeypatch: pytest.MonkeyPatch) -> dict[str, ControllerSpec]:
    """Every controller's labels changed, nothing else; returns the specs as they were."""
    before = dict(CONTROLLER_SPECS)
    for name, spec in before.items():
        monkeypatch.setitem(
            CONTROLLER_SPECS,
            name,
            dataclasses.replace(
                spec,
                display_name=f"Zeta{spec.code}",
                prose=f"zeta control {spec.code}",
                description=f"zeta impedance control {spec.code}",
                heading=f"zeta table {spec.code} ({{law}} law)",
            ),
        )
    return before


def _old_words(before: dict[str, ControllerSpec]) -> re.Pattern[str]:
    return _words(before)


def test_a_new_label_shows_in_the_verdict_and_the_summary_card(
    session: SessionResult, monkeypatch: pytest.MonkeyPatch
) -> None:
    before = _relabel(monkeypatch)
    base, learner = CONTROLLER_SPECS[BASELINE], CONTROLLER_SPECS[LEARNER]
    lines = verdict(session, 2, CONTROLLERS).lines
    text = " ".join(x.text for x in lines)
    assert lines[2].text.startswith(f"Against {base.prose}: {learner.prose}'s torque error is ")
    assert f"Help: {learner.display_name} holds" in lines[1].text
    assert all(s.display_name in lines[0].text for s in CONTROLLER_SPECS.values()), lines[0]
    assert not _old_words(before).search(text), text
    alone = verdict(session, 2, (LEARNER,)).line("comparison").text
    assert alone == f"Comparison: {base.prose} is hidden (Controller ▸ Show: both, to compare)."

    card = summary_html(session, 2, CONTROLLERS)
    for spec in CONTROLLER_SPECS.values():
        assert f">{spec.display_name}</th>" in card
    assert html.escape(f"{learner.prose}'s TTR is lower") in card  # the recovering patient's
    assert not _old_words(before).search(re.sub(r"title='[^']*'", "", card)), card


def test_a_new_label_shows_in_the_command_line_table(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    before = _relabel(monkeypatch)
    assert main(["simulate", "--set", "session.iterations=2"]) == 0
    out = capsys.readouterr().out
    law = scenario_config("paper-variable-force").controller.law
    headings = [line for line in out.splitlines() if line.startswith("zeta table")]
    assert headings == [f"zeta table {CONTROLLER_SPECS[n].code} ({law} law)" for n in CONTROLLERS]
    for spec in before.values():
        assert spec.heading.format(law=law) not in out
