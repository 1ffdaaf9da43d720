"""Chart data built once per result (``reporting.figures._cache``): every tab showing the same
result gets the very arrays built for the first, equal to a fresh build, read-only, and gone with
the result."""

from __future__ import annotations

import gc

import numpy as np
import pytest

from rehab_dashboard.core.config import Config
from rehab_dashboard.core.simulation import run_session
from rehab_dashboard.reporting.figures import CHARTS, trace_data
from rehab_dashboard.reporting.figures._cache import MAX_PER_RESULT
from rehab_dashboard.reporting.figures.convergence import (
    CONVERGENCE_CHARTS,
    convergence_data,
    convergence_extras,
)

SHORT = {"session.iterations": 2, "fuzzy.enabled": False}
BOTH = ("ilic", "impedance")


def test_one_result_is_drawn_once_for_every_tab_and_as_a_fresh_build_would() -> None:
    result = run_session(Config().with_overrides(SHORT))
    first = trace_data(result, 2, CHARTS[0], BOTH, 1, cursor=0.25)
    again = trace_data(result, 2, CHARTS[0], BOTH, 1, cursor=0.25)
    assert again is first
    fresh = trace_data.__wrapped__(result, 2, CHARTS[0], BOTH, 1, cursor=0.25)  # type: ignore[attr-defined]
    assert len(fresh) == len(first)
    assert all(np.array_equal(a, b, equal_nan=True) for a, b in zip(first, fresh, strict=True))
    with pytest.raises(ValueError, match="read-only"):
        first[1][0] = 0.0  # what one tab is given, no one may change
    # another iteration, cursor or chart is another drawing
    assert trace_data(result, 1, CHARTS[0], BOTH, 1, cursor=0.25) is not first
    assert trace_data(result, 2, CHARTS[0], BOTH, 1, cursor=0.5) is not first
    extras = convergence_extras(result)
    conv = convergence_data(result, CONVERGENCE_CHARTS[0], BOTH, selected=2, extras=extras)
    assert convergence_data(result, CONVERGENCE_CHARTS[0], BOTH, selected=2, extras=extras) is conv


def test_another_result_is_drawn_from_its_own_data() -> None:
    a = run_session(Config().with_overrides(SHORT))
    b = run_session(Config().with_overrides({**SHORT, "controller.kp": 30.0}))
    da = trace_data(a, 2, CHARTS[1], BOTH, 1)
    db = trace_data(b, 2, CHARTS[1], BOTH, 1)
    assert not np.array_equal(da[1], db[1], equal_nan=True)  # τ differs with K_P


def test_what_is_kept_goes_with_the_result() -> None:
    kept = trace_data.kept  # type: ignore[attr-defined]
    result = run_session(Config().with_overrides(SHORT))
    for k in (1, 2):
        trace_data(result, k, CHARTS[0], BOTH, 1)
    assert id(result) in kept and len(kept[id(result)][1]) == 2
    rid = id(result)
    del result
    gc.collect()
    assert rid not in kept


def test_a_playing_cursor_keeps_at_most_the_cap() -> None:
    kept = trace_data.kept  # type: ignore[attr-defined]
    result = run_session(Config().with_overrides(SHORT))
    for i in range(MAX_PER_RESULT + 10):
        trace_data(result, 1, CHARTS[0], BOTH, 1, cursor=i / (MAX_PER_RESULT + 10))
    assert len(kept[id(result)][1]) == MAX_PER_RESULT
