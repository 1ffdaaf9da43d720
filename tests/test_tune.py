"""``rehab-dashboard tune``: the spec's refusals, the directory, the objective against the cohort
run directly, seeded trials, resume, and the report's changed rules."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pandas as pd
import pytest

from rehab_dashboard.cli.main import main
from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.library.cohort_run import run_cohort
from rehab_dashboard.library.fis import fis_system, fis_text
from rehab_dashboard.library.tune import apply_params, run_tune, score, start_params, system_values
from rehab_dashboard.library.tune_spec import parse_tune_spec
from rehab_dashboard.reporting.tune_report import changes, write_tune_report

COHORT = {
    "scenario": "recovering-patient",
    "n": 3,
    "seed": 3,
    "controllers": ["ilic"],
    "set": {"session.iterations": 3, "limb.spasm_iteration": 2},
    "vary": {"limb.recovery": {"dist": "uniform", "low": 0.2, "high": 0.6}},
}
SPEC = {
    "name": "small",
    "cohort": COHORT,
    "search": ["rules", "terms"],
    "seed": 5,
    "trials": 3,
    "objective": {"force_rms_last": 1.0, "peak_torque_last": 0.01},
    "validation": {"seed": 99, "n": 2},
}


def _spec(**changes: object) -> object:
    return parse_tune_spec({**SPEC, **changes})


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"cohort": {**COHORT, "set": {"fuzzy.enabled": False}}},
         "cohort: fuzzy.enabled is false in its base; allowed: true"),
        ({"objective": {"force_rms": 1.0}}, "objective.force_rms: unknown measure; allowed: "),
        ({"validation": {"seed": 3}}, "validation.seed: 3 is the search cohort's seed"),
        ({"search": ["weights"]}, "search: ['weights']; allowed: a list of rules | terms"),
        ({"controller": "impedance"}, "controller: 'impedance' is not run by the cohort"),
        ({"trials": 0}, "trials: 0 is out of range; allowed: an integer in [1, 100000]"),
        ({"budget": 3}, "budget: unknown key of a tune spec"),
    ],
)  # fmt: skip
def test_a_bad_spec_is_refused_naming_the_key(change: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError) as err:
        parse_tune_spec({**SPEC, **change})
    assert str(err.value).startswith(message) and "\n" not in str(err.value)


@pytest.fixture(scope="module")
def searched(tmp_path_factory: pytest.TempPathFactory) -> tuple[object, Path]:
    out = tmp_path_factory.mktemp("tune") / "run"
    spec = _spec()
    result = run_tune(spec, out, workers=1, quiet=True, report=write_tune_report)
    return result, out


def test_the_directory_holds_the_best_system_the_trials_and_the_report(searched) -> None:
    result, out = searched
    assert sorted(p.name for p in out.iterdir()) == [
        "best.fis", "report.html", "study.journal", "trials.parquet", "tune.json",
    ]  # fmt: skip
    trials = pd.read_parquet(out / "trials.parquet")
    assert trials["trial"].tolist() == [0, 1, 2] and set(trials["state"]) == {"COMPLETE"}
    best = fis_system((out / "best.fis").read_bytes())
    assert best == result.best
    i = int(trials["objective"].idxmin())
    params = {c[6:]: trials.loc[i, c] for c in trials if c.startswith("param ")}
    assert fis_text(apply_params(result.start, params)) == (out / "best.fis").read_text("utf-8")
    report = (out / "report.html").read_text("utf-8")
    for what, before, after in changes(result.start, result.best):
        assert f"<td>{what}</td><td>{before}</td><td>{after}</td>" in report.replace("&#x27;", "'")


def test_the_first_trial_is_the_start_and_scores_as_its_cohort_run_directly(searched) -> None:
    result, _ = searched
    spec = result.spec
    trials = result.trials
    first = {c[6:]: trials.loc[0, c] for c in trials if c.startswith("param ")}
    assert first == {k: v for k, v in start_params(spec).items()}
    direct = score(spec, spec.cohort, run_cohort(spec.cohort, workers=1, quiet=True))
    assert trials.loc[0, "objective"] == direct["objective"]
    assert direct["objective"] == pytest.approx(
        direct["force_rms_last"] + 0.01 * direct["peak_torque_last"], rel=1e-15
    )
    # the validation figures are those of the held-out cohort run directly with each system
    for name, system in (("start", result.start), ("best", result.best)):
        cohort = dataclasses.replace(
            spec.validation, base=spec.validation.base.with_overrides(system_values(system))
        )
        got = score(spec, spec.validation, run_cohort(cohort, workers=1, quiet=True))
        assert result.validation[name] == got
    assert spec.validation.seed != spec.cohort.seed


def test_the_same_seed_gives_the_same_trials_and_resume_continues(tmp_path: Path, searched) -> None:
    result, _ = searched
    again = run_tune(_spec(), tmp_path / "a", workers=1, quiet=True)
    timeless = ["seconds"]  # the one column that is not a function of the spec
    pd.testing.assert_frame_equal(
        again.trials.drop(columns=timeless), result.trials.drop(columns=timeless)
    )
    run_tune(_spec(), tmp_path / "b", trials=2, workers=1, quiet=True)
    more = run_tune(_spec(), tmp_path / "b", trials=4, workers=1, quiet=True, resume=True)
    assert more.trials["trial"].tolist() == [0, 1, 2, 3]
    pd.testing.assert_frame_equal(
        more.trials.drop(columns=timeless).iloc[:2], result.trials.drop(columns=timeless).iloc[:2]
    )
    # a resumed sampler does not replay the first start's proposals
    cols = [c for c in more.trials if c.startswith("param ")]
    assert more.trials.loc[2, cols].tolist() != result.trials.loc[1, cols].tolist()


def test_cli_tune_refuses_a_used_directory_and_a_bad_spec_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = tmp_path / "t.toml"
    spec.write_text('cohort = "missing.toml"\n', encoding="utf-8")
    assert main(["tune", str(spec), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing.toml" in err[0]
    (tmp_path / "cohort.toml").write_text('scenario = "recovering-patient"\nn = 2\n', "utf-8")
    spec.write_text('cohort = "cohort.toml"\ntrials = 1\n', encoding="utf-8")
    used = tmp_path / "used"
    used.mkdir()
    (used / "x").write_text("", "utf-8")
    assert main(["tune", str(spec), "--out", str(used)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        f"rehab-dashboard: error: --out: {used} is not empty; allowed: a new or empty directory, "
        "or --resume"
    ]
