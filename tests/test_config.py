"""Configuration: every key of design section 12 with unit and range, files, scenarios, refusals."""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from importlib import resources

import pytest

from rehab_dashboard.core.config import (
    DEFAULT_RULES,
    SCENARIOS,
    Config,
    ConfigError,
    param_table,
)
from rehab_dashboard.library.scenarios import load_config, scenario_config

DESIGN_KEYS = """
robot.m1 robot.m2 robot.l1 robot.l2 robot.lc1 robot.lc2 robot.I1 robot.I2 robot.g
limb.stiffness limb.damping limb.rom limb.effort limb.recovery limb.recovery_end
limb.spasm_iteration limb.spasm_start limb.spasm_duration limb.spasm_gain
exercise.target exercise.amplitude exercise.initial_state
controller.law controller.kp controller.rho controller.md controller.cd controller.kd
controller.delta controller.sigma_max controller.lam controller.rho_ff controller.stop_tol
fuzzy.enabled fuzzy.rules fuzzy.force_normalised sensing.filter_tau sensing.encoder_noise
disturbance.amplitude session.iterations session.seed session.dt session.integrator
""".split()


def test_every_design_key_exists_with_unit_and_range():
    rows = {r.key: r for r in param_table(Config())}
    missing = [k for k in DESIGN_KEYS if k not in rows]
    assert not missing
    for r in rows.values():
        assert r.allowed and r.doc, r.key


def test_defaults_are_the_design_values():
    c = Config()
    assert (c.robot.m1, c.robot.l1, c.robot.lc1, c.robot.I1, c.robot.g) == (1, 0.5, 0.2, 0.05, 9.81)
    assert (c.limb.stiffness, c.limb.damping) == (30, 0.5)
    assert (c.controller.law, c.controller.delta, c.controller.sigma_max) == ("recommended", 10, 50)
    assert (c.controller.lam, c.controller.rho_ff, c.controller.ff_max) == (40, 2, 100)
    assert (c.controller.md, c.controller.cd, c.controller.kd) == (1, 1, 0.5)
    assert c.sensing.filter_tau == 0.02 and c.session.dt == 0.001
    assert list(c.fuzzy.rules) == DEFAULT_RULES


@pytest.mark.parametrize("name", SCENARIOS)
def test_scenarios_load_by_name(name):
    cfg = scenario_config(name)
    assert cfg.scenario == name


def test_scenarios_match_the_design_table():
    c = scenario_config("paper-constant-force")
    assert (c.exercise.target, c.exercise.amplitude, c.controller.kp, c.controller.rho) == (
        "constant", 2.0, 12.0, 15.0)  # fmt: skip
    assert c.exercise.initial_state == (0.0, 0.0, 1.0, 0.0) and not c.fuzzy.enabled
    v = scenario_config("paper-variable-force")
    assert (v.exercise.target, v.controller.kp, v.controller.rho) == ("sinusoidal", 10.0, 10.0)
    assert v.exercise.initial_state == pytest.approx((0.0, 2 * math.pi, 1.0, 0.0))
    r = scenario_config("recovering-patient")
    assert (r.limb.recovery, r.limb.recovery_end, r.limb.spasm_iteration) == (0.3, 0.9, 8)
    assert (r.session.iterations, r.session.seed, r.fuzzy.enabled) == (12, 1, True)


def test_scenario_and_rule_files_are_installed_data():
    root = resources.files("rehab_dashboard").joinpath("assets")
    for name in SCENARIOS:
        assert root.joinpath(f"scenarios/{name}.toml").is_file()
    rules = tomllib.loads(root.joinpath("default-rules.toml").read_text(encoding="utf-8"))
    assert [c for row in rules["fuzzy"]["rules"] for c in row] == DEFAULT_RULES


def test_a_copied_scenario_file_loads_with_edits(tmp_path):
    src = resources.files("rehab_dashboard").joinpath("assets/scenarios/paper-variable-force.toml")
    text = src.read_text(encoding="utf-8").replace("kp = 10.0", "kp = 14.0")
    path = tmp_path / "mine.toml"
    path.write_text(text, encoding="utf-8")
    assert load_config(path).controller.kp == 14.0


def test_json_file_round_trip(tmp_path):
    cfg = scenario_config("recovering-patient").with_overrides({"controller.kp": 11})
    path = tmp_path / "c.json"
    path.write_text(json.dumps(cfg.to_mapping()), encoding="utf-8")
    back = load_config(path)
    assert back.diff(cfg) == {}
    assert back == cfg


def test_overrides_from_strings():
    cfg = Config().with_overrides(
        {
            "controller.kp": "12",
            "fuzzy.enabled": "true",
            "session.iterations": "5",
            "limb.recovery": "0.5",
            "exercise.initial_state": "[0, 0, 1, 0]",
            "fuzzy.rules": " ".join(["ZE"] * 25),
        }
    )
    assert cfg.controller.kp == 12.0 and cfg.fuzzy.enabled and cfg.session.iterations == 5
    assert cfg.limb.recovery == 0.5 and cfg.exercise.initial_state == (0, 0, 1, 0)
    assert cfg.fuzzy.rules == ("ZE",) * 25
    assert cfg.with_overrides({"limb.recovery": "none"}).limb.recovery is None


def test_rules_accept_a_nested_table_and_lower_case():
    nested = [DEFAULT_RULES[i : i + 5] for i in range(0, 25, 5)]
    nested[0][0] = "nb"
    cfg = Config().with_overrides({"fuzzy.rules": nested})
    assert list(cfg.fuzzy.rules) == DEFAULT_RULES


@pytest.mark.parametrize(
    ("key", "value", "words"),
    [
        ("controller.kp", -1, ["controller.kp", "-1", "[0, 10000]"]),
        ("controller.kp", "nan", ["controller.kp", "nan"]),
        ("controller.kp", math.inf, ["controller.kp", "inf"]),
        ("controller.kp", "abc", ["controller.kp", "abc", "not a number"]),
        ("session.iterations", "2.5", ["session.iterations", "integer"]),
        ("session.iterations", 0, ["session.iterations", "[1, 1000]"]),
        ("controller.law", "magic", ["controller.law", "magic", "recommended"]),
        ("fuzzy.enabled", "maybe", ["fuzzy.enabled", "maybe", "true | false"]),
        ("fuzzy.enabled", 1, ["fuzzy.enabled", "boolean"]),
        ("exercise.amplitude", 0, ["exercise.amplitude", "[1e-06, 50]"]),
        ("exercise.initial_state", [0, 1], ["exercise.initial_state", "4 numbers"]),
        ("fuzzy.rules", ["ZE"] * 24, ["fuzzy.rules", "25", "24"]),
        ("fuzzy.rules", ["ZE"] * 24 + ["XX"], ["fuzzy.rules", "XX", "NB NS ZE PS PB"]),
        ("fuzzy.rules", [["ZE"] * 5] * 4, ["fuzzy.rules", "5×5"]),
        ("no.such_key", 1, ["no.such_key", "unknown"]),
        ("controller.nope", 1, ["controller.nope", "unknown"]),
    ],
)
def test_bad_values_are_refused_naming_key_value_and_range(key, value, words):
    with pytest.raises(ConfigError) as exc:
        Config().with_overrides({key: value})
    for w in words:
        assert w in str(exc.value), (w, str(exc.value))


def test_a_refused_override_leaves_the_config_unchanged():
    cfg = scenario_config("paper-variable-force")
    before = cfg.to_flat()
    with pytest.raises(ConfigError):
        cfg.with_overrides({"controller.kp": 12, "controller.rho": -5})
    assert cfg.to_flat() == before


@pytest.mark.parametrize(
    ("text", "suffix", "words"),
    [
        ("[controller\nkp = 1", ".toml", ["not valid TOML"]),
        ("{not json", ".json", ["not valid JSON"]),
        ("[1, 2]", ".json", ["table of sections"]),
        ("[bogus]\nx = 1\n", ".toml", ["bogus", "unknown section"]),
        ("[controller]\nkp = 'high'\n", ".toml", ["controller.kp", "'high'"]),
    ],
)
def test_bad_files_are_refused(tmp_path, text, suffix, words):
    path = tmp_path / f"bad{suffix}"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError) as exc:
        load_config(path)
    for w in words:
        assert w in str(exc.value)


def test_a_missing_file_is_refused(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(tmp_path / "nope.toml")


def test_unknown_scenario_lists_the_known_ones():
    with pytest.raises(ConfigError, match="paper-variable-force"):
        scenario_config("nope")


def test_combinations_that_cannot_mean_what_they_say_are_refused():
    with pytest.raises(ConfigError, match=r"limb\.recovery_end.*needs limb\.recovery"):
        Config().with_overrides({"limb.recovery_end": 0.5})
    cfg = scenario_config("recovering-patient")
    assert cfg.notes() == []
    short = cfg.with_overrides({"session.iterations": 5})
    assert short.notes() == [
        "limb.spasm_iteration = 8 is beyond session.iterations = 5: no spasm in this session"
    ]


def test_a_file_that_is_not_utf8_is_refused(tmp_path):
    path = tmp_path / "latin.toml"
    path.write_bytes(b"\xff\xfe[controller]\n")
    with pytest.raises(ConfigError, match="not UTF-8"):
        load_config(path)


def test_any_suffix_but_json_is_read_as_toml(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("controller: {kp: 3}", encoding="utf-8")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(path)


def test_allowed_ranges_print_integers_plainly():
    rows = {r.key: r for r in param_table(Config())}
    assert rows["session.seed"].allowed == "[0, 4294967295]"


def test_every_refusal_is_a_rehab_error_and_config_errors_stay_value_errors():
    from rehab_dashboard.cli.common import CommandError
    from rehab_dashboard.core.errors import RehabError
    from rehab_dashboard.library.fis import FisError
    from rehab_dashboard.library.importer import CSVImportError
    from rehab_dashboard.library.io import SessionFileError
    from rehab_dashboard.library.store import StoreError
    from rehab_dashboard.library.urdf import UrdfError

    for cls in (ConfigError, SessionFileError, CSVImportError, StoreError, CommandError, FisError,
                UrdfError):  # fmt: skip
        assert issubclass(cls, RehabError), cls
    assert issubclass(ConfigError, ValueError)
    with pytest.raises(RehabError, match=r"controller\.kp"):
        Config().with_overrides({"controller.kp": -1})


@pytest.mark.parametrize("key", ["no.such_key", "controller.nope", "nodot"])
def test_an_unknown_key_is_named_without_command_line_flags(key):
    with pytest.raises(ConfigError) as exc:
        Config().with_overrides({key: 1})
    message = str(exc.value)
    assert message.startswith(f"{key}: unknown key")
    assert "--" not in message and "rehab-dashboard" not in message


def test_a_file_refusal_names_the_file_not_a_flag(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[controller\n", encoding="utf-8")
    with pytest.raises(ConfigError) as exc:
        load_config(path)
    assert str(path) in str(exc.value) and "--config" not in str(exc.value)


@pytest.mark.parametrize(
    ("text", "expected"),
    [("45,5", 45.5), (" 0,25 ", 0.25), ("1e2", 100.0), ("12", 12.0)],
)
def test_a_typed_number_may_use_a_decimal_comma(text: str, expected: float) -> None:
    """The dashboard's fields and ``--set`` read what a person types: "45,5" is 45.5."""
    cfg = Config().with_overrides({"limb.stiffness": text})
    assert cfg.limb.stiffness == expected


@pytest.mark.parametrize("text", ["1,000.5", "1,2,3", "1_000"])
def test_a_comma_that_is_not_a_decimal_comma_is_refused(text: str) -> None:
    with pytest.raises(ConfigError, match=r"limb\.stiffness: .* is not a number"):
        Config().with_overrides({"limb.stiffness": text})


def _list_keys() -> list[tuple[str, dataclasses.Field]]:
    from rehab_dashboard.core.config.model import GROUPS

    return [
        (f"{group}.{f.name}", f)
        for group, cls in GROUPS.items()
        for f in dataclasses.fields(cls)
        if isinstance(f.default, tuple) and not f.metadata["choices"]
    ]


def test_a_list_key_of_choices_takes_only_them() -> None:
    """robot.joint_signs: each item -1 or 1 (design section 2a), said so when refused."""
    row = next(r for r in param_table(Config()) if r.key == "robot.joint_signs")
    assert row.allowed == "2 numbers, each -1 or 1"
    assert Config().with_overrides({"robot.joint_signs": [1, -1]}).robot.joint_signs == (1.0, -1.0)
    with pytest.raises(ConfigError) as refused:
        Config().with_overrides({"robot.joint_signs": [1, 0.5]})
    assert str(refused.value) == (
        "robot.joint_signs[1]: 0.5 is not allowed; allowed: 2 numbers, each -1 or 1"
    )


@pytest.mark.parametrize(("key", "f"), _list_keys(), ids=lambda x: x if isinstance(x, str) else "")
def test_a_list_keys_allowed_range_is_the_one_it_checks(key: str, f: dataclasses.Field) -> None:
    """The range printed for a list key (tables, messages) is its metadata's, and the check
    refuses exactly outside it: just past either bound is refused naming the item, the bound
    itself is accepted."""
    lo, hi, n = f.metadata["lo"], f.metadata["hi"], len(f.default)
    row = next(r for r in param_table(Config()) if r.key == key)
    assert lo is not None and hi is not None
    assert row.allowed == f"{n} numbers in [{lo:g}, {hi:g}]"
    base = list(f.default)
    for bound, past in ((lo, lo - abs(lo) * 1e-9 - 1e-12), (hi, hi + abs(hi) * 1e-9 + 1e-12)):
        values = list(base)
        values[n - 1] = bound
        Config().with_overrides({key: values})
        values[n - 1] = past
        with pytest.raises(ConfigError) as refused:
            Config().with_overrides({key: values})
        assert str(refused.value).startswith(f"{key}[{n - 1}]: ")
        assert str(refused.value).endswith(f"is out of range; allowed: [{lo:g}, {hi:g}]")


def test_the_rule_tables_allowed_text_comes_from_its_labels() -> None:
    row = next(r for r in param_table(Config()) if r.key == "fuzzy.rules")
    assert row.allowed == "25 of NB NS ZE PS PB"


def test_every_key_has_a_label_and_plain_words_and_only_keys_have_them():
    from rehab_dashboard.core.config.texts import KEY_TEXTS, field_label, help_text

    rows = {r.key: r for r in param_table(Config())}
    assert set(KEY_TEXTS) == set(rows)
    for key, r in rows.items():
        assert r.label == KEY_TEXTS[key].label and r.help == KEY_TEXTS[key].help
        assert r.help.endswith(".") and len(r.help) > 30, key
        assert key not in r.label  # a label is words, not the key
        hint = help_text(key, r.unit, r.allowed)
        assert hint.startswith(r.help) and f"Allowed: {r.allowed}." in hint
        assert hint.endswith(f"Key: {key}.")
    assert field_label("controller.kp", "1/s²") == "K_P [1/s²]"
    assert field_label("controller.delta", "mixed (eq. 3)") == "δ boundary layer (R1)"
    assert field_label("session.iterations", "1") == "Iterations N"


def test_every_measure_has_plain_words():
    from rehab_dashboard.core.glossary import MEASURE_HELP
    from rehab_dashboard.core.simulation import METRIC_KEYS

    assert set(MEASURE_HELP) == set(METRIC_KEYS)
    assert all(text.endswith(".") for text in MEASURE_HELP.values())
