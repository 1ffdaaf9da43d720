"""The parameter reference, ``docs/parameters.md``, says what the config does.

The page is generated from the config (``python tools/parameters.py``); a changed default, unit,
range or description must come with the page that documents it.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _tool():
    spec = importlib.util.spec_from_file_location("parameters", ROOT / "tools" / "parameters.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_parameter_page_is_the_config_as_it_is() -> None:
    page = (ROOT / "docs" / "parameters.md").read_text(encoding="utf-8")
    assert page == _tool().render(), "docs/parameters.md is out of date: python tools/parameters.py"


def test_the_parameter_page_lists_every_key_once_with_its_range() -> None:
    from rehab_dashboard.core.config import Config, param_table

    page = (ROOT / "docs" / "parameters.md").read_text(encoding="utf-8")
    for row in param_table(Config()):
        lines = [ln for ln in page.splitlines() if ln.startswith(f"| `{row.key}` |")]
        assert len(lines) == 1, row.key
        assert row.allowed.replace("|", "\\|") in lines[0], row.key


def test_the_page_and_show_config_give_each_key_the_same_words(capsys) -> None:
    from rehab_dashboard.cli.main import main
    from rehab_dashboard.core.config import Config, param_table
    from rehab_dashboard.core.glossary import MEASURE_HELP, TERMS

    page = (ROOT / "docs" / "parameters.md").read_text(encoding="utf-8")
    assert main(["simulate", "--show-config"]) == 0
    shown = capsys.readouterr().out.splitlines()
    for row in param_table(Config()):
        line = next(ln for ln in page.splitlines() if ln.startswith(f"| `{row.key}` |"))
        cells = [c.strip().replace("\\|", "|") for c in line.split(" | ")]
        assert cells[1] == row.label and cells[-1].removesuffix(" |") == row.help, row.key
        printed = next(ln for ln in shown if ln.startswith(f"{row.key} "))
        assert printed.endswith(f"  {row.label}: {row.help}"), row.key
    for words in (*MEASURE_HELP.values(), *TERMS.values()):
        assert words.replace("|", "\\|") in page
