"""Tests written for the mutants of ``tools/mutation.py --package library reporting dashboard``
that the rest of the suite let live.

Each checks a behaviour a person meets (a limit the README states, a refusal, a value shown), not
the mutated line's text.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from test_library_mutants import readme_limits_mb
from test_urdf import arm_urdf

from rehab_dashboard.core.config import Config
from rehab_dashboard.core.simulation import run_session
from rehab_dashboard.dashboard.panel.bindings import Control, shown_value
from rehab_dashboard.library import csv_format, fis, session, strict_read, urdf
from rehab_dashboard.library.importer import parse_recording
from rehab_dashboard.library.io import session_from_result
from rehab_dashboard.library.recorded_target import recorded_target
from rehab_dashboard.library.scenarios import scenario_config
from rehab_dashboard.library.session_read import MAX_NOTE, load_session
from rehab_dashboard.library.store import SessionStore, StoredSession, StoreError
from rehab_dashboard.library.twin import TwinFit

ROOT = Path(__file__).resolve().parents[1]
MB = 2**20


def test_the_file_limits_are_those_the_readme_states() -> None:
    """README: "1 MB for a config, a URDF, a .fis or a cohort spec, 50 MB for a CSV log by
    default, 200 MB for a session file"."""
    limits = readme_limits_mb()
    small, csv, sessions = (limits[k] * MB for k in ("small", "csv", "session"))
    assert strict_read.MAX_CONFIG_BYTES == urdf.MAX_URDF_BYTES == fis.MAX_BYTES == small
    assert csv_format.MAX_BYTES == csv and csv_format.ImportOptions().max_bytes == csv
    assert session.MAX_FILE_BYTES == sessions


def test_a_session_file_one_byte_over_200_mb_is_refused_before_it_is_read(tmp_path) -> None:
    big = tmp_path / "big.json"
    with big.open("wb") as fh:  # sparse: no 200 MB written
        fh.truncate(200 * MB + 1)
    with pytest.raises(session.SessionFileError, match="200 MB"):
        load_session(big)


@pytest.mark.parametrize("record", [TwinFit, StoredSession, Control])
def test_records_shared_between_tabs_and_threads_cannot_be_changed(record: type) -> None:
    """A fit, a library row and a control are read by several tabs: they are frozen."""
    assert dataclasses.is_dataclass(record)
    assert record.__dataclass_params__.frozen  # type: ignore[attr-defined]


def test_a_list_reads_as_its_numbers_in_brackets() -> None:
    assert shown_value([0.397507113531, 2.0, 1e9]) == "[0.3975, 2, 1e+09]"
    assert shown_value((1, None, True)) == "[1, none, on]"
    assert shown_value([]) == "[]"


def test_a_note_of_the_longest_length_is_kept_and_one_more_refused(tmp_path) -> None:
    store = SessionStore(tmp_path / "lib.sqlite3")
    assert bool(store) and len(store) == 0  # an empty library is still a library
    result = run_session(scenario_config("paper-constant-force").with_overrides(
        {"session.iterations": 1}))  # fmt: skip
    row = store.save(session_from_result(result, "Monday"))
    assert store.set_note(row.id, "x" * MAX_NOTE).id == row.id
    with pytest.raises(StoreError, match=f"note: {MAX_NOTE + 1} characters; allowed: at most"):
        store.set_note(row.id, "x" * (MAX_NOTE + 1))


def test_a_negative_principal_inertia_is_refused_even_when_the_axis_moment_is_positive() -> None:
    flat = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    bad = arm_urdf(principal=((-0.004, 0.031, 0.029), (0.003, 0.018, 0.017)), rpy=flat)
    with pytest.raises(urdf.UrdfError, match=r"ixx, iyy, izz = -0\.004, 0\.031, 0\.029"):
        urdf.urdf_values(bad.encode(), source="bad.urdf")


def test_a_point_mass_link_is_refused_below_the_models_inertia_floor() -> None:
    """Zero inertia about the centre of mass (a point mass) is below ``robot.I1``'s floor: the
    file is refused in one line naming the link and the floor, not read as another arm."""
    point = arm_urdf(principal=((0.0, 0.0, 0.0), (0.003, 0.018, 0.017)))
    with pytest.raises(urdf.UrdfError, match=r"link 'upper' has inertia 0 kg·m².*at least 1e-06"):
        urdf.urdf_values(point.encode(), source="point.urdf")
    almost = arm_urdf(principal=((2e-6, 2e-6, 2e-6), (0.003, 0.018, 0.017)))
    values = urdf.urdf_values(almost.encode(), source="almost.urdf")
    assert values["robot.I1"] == pytest.approx(2e-6) and values["robot.I2"] > 0.0


def test_a_constant_target_below_one_newton_metre_is_read_as_constant() -> None:
    t = np.arange(200) * 1e-3
    rows = ["t,q1,q2,F1,F2,Fkd1,Fkd2"] + [f"{float(x)!r},0,1,0.4,0.4,0.5,0.5" for x in t]
    rec = parse_recording(("\n".join(rows) + "\n").encode())
    target = recorded_target(rec, Config())
    assert (target.profile, target.nominal, target.amplitudes) == ("constant", 0.5, (0.5,))
