"""A session's measures without its traces (measure_session): run_session's to the bit, in
blocks of iterations, in memory that does not grow with the session; and the command line that
prints them."""

from __future__ import annotations

import json
import tracemalloc

import bits
import numpy as np
import pytest
from bits import same

from rehab_dashboard.cli.main import main
from rehab_dashboard.core import simulation
from rehab_dashboard.core.config import Config
from rehab_dashboard.core.controllers import controller_spec
from rehab_dashboard.core.session_parts import first_carry, run_compiled, session_inputs
from rehab_dashboard.core.simulation import (
    Cancelled,
    _stack,
    measure_session,
    run_session,
    session_metrics,
)
from rehab_dashboard.library.scenarios import scenario_config

CASES = [
    *bits.CASES,
    ("paper-constant-force", {"controller.law": "printed"}),  # ILIC diverges at 17
    ("recovering-patient", {"controller.law": "printed"}),  # with the adapter, at 26
]  # fmt: skip


def assert_same_runs(got, want) -> None:
    """``got`` (a SessionMeasures) has the runs of ``want`` (a SessionResult), to the bit."""
    assert list(got.runs) == list(want.runs)
    for ctl, run in want.runs.items():
        mine = got.runs[ctl]
        assert mine.controller == run.controller == ctl
        assert mine.diverged_at == run.diverged_at, ctl
        assert len(mine.metrics) == len(run.metrics), ctl
        for a, b in zip(mine.metrics, run.metrics, strict=True):
            bad = [k for k, v in vars(b).items() if not same(getattr(a, k), v)]
            assert not bad, (ctl, b.k, {k: (getattr(a, k), getattr(b, k)) for k in bad})
    assert got.to_dict() == want.to_dict()


@pytest.mark.parametrize("rows", [8, 3, 1])
@pytest.mark.parametrize(("name", "overrides"), CASES)
def test_the_measures_in_blocks_are_run_sessions_to_the_bit(name, overrides, rows, monkeypatch):
    """30 iterations in blocks of 8, 3 and 1: every block hands ILIC's memory and learning stop
    to the next, and a divergence inside a later block ends the run where run_session's ends."""
    cfg = scenario_config(name).with_overrides({"session.iterations": 30, **overrides})
    want = run_session(cfg)
    monkeypatch.setattr(simulation, "_BLOCK_SAMPLES", rows * session_inputs(cfg).t.size)
    for parallel in (True, False):
        assert_same_runs(measure_session(cfg, parallel=parallel), want)
    rows_of = session_metrics(cfg)
    assert {c: [vars(m) for m in r.metrics] for c, r in want.runs.items()}.keys() == rows_of.keys()
    for ctl, run in want.runs.items():
        assert len(rows_of[ctl]) == len(run.metrics)
        for a, m in zip(rows_of[ctl], run.metrics, strict=True):
            assert all(same(a[k], v) for k, v in vars(m).items()), (ctl, m.k)
    if overrides.get("controller.law") == "printed":
        assert want.ilic.diverged_at in (17, 26)  # inside a later block for every block size


def test_a_block_hands_the_learning_stop_to_the_next():
    """ILIC stops learning in the first block: the iterations after it, in later blocks, stay
    frozen and keep the memory of the iteration that stopped it, as in one call."""
    cfg = scenario_config("paper-variable-force").with_overrides(
        {"session.iterations": 12, "controller.stop_tol": 10.0, "fuzzy.enabled": False}
    )
    spec, shared = controller_spec("ilic"), session_inputs(cfg)
    whole = run_compiled(cfg, spec, shared, _stack(cfg, shared))
    assert whole.frozen.any() and not whole.frozen.all()  # the stop falls inside the session
    stack = _stack(cfg.with_overrides({"session.iterations": 5}), shared)
    carry = first_carry(cfg, shared)
    blocks = [run_compiled(cfg, spec, shared, stack, first, carry) for first in (0, 5, 10)]
    assert [b.first for b in blocks] == [0, 5, 10] and [b.done for b in blocks] == [5, 5, 2]
    assert np.array_equal(np.concatenate([b.frozen for b in blocks]), whole.frozen)
    assert np.array_equal(np.concatenate([b.measures for b in blocks]), whole.measures)
    # a later block without the carry would start from no memory: refused, by name
    with pytest.raises(ValueError, match=r"first = 5 needs the carry.*allowed without one"):
        run_compiled(cfg, spec, shared, stack, 5)


def _peak_mib(run) -> float:
    """The most memory ``run()`` held at once beyond what it started with [MiB] (numpy's arrays
    are traced)."""
    tracemalloc.start()
    try:
        run()
        return tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()


def test_the_memory_of_the_measures_does_not_grow_with_the_session():
    short = scenario_config("paper-variable-force").with_overrides({"session.iterations": 8})
    long = short.with_overrides({"session.iterations": 200})
    for cfg in (short, long):
        measure_session(cfg)  # this thread's stack kept
    grown = _peak_mib(lambda: measure_session(long)) - _peak_mib(lambda: measure_session(short))
    traced = _peak_mib(lambda: run_session(long)) - _peak_mib(lambda: run_session(short))
    # the draws (1.5 MiB) and the measures' rows grow with the session; the samples do not
    assert grown < 6.0, grown
    assert traced > 40.0, traced  # 192 more iterations of traces: some 50 MiB


def test_a_session_measured_can_be_stopped_between_iterations():
    cfg = scenario_config("recovering-patient").with_overrides({"session.iterations": 20})
    asked = []

    def stop() -> bool:
        asked.append(1)
        return len(asked) > 12

    with pytest.raises(Cancelled, match="stopped before iteration"):
        measure_session(cfg, parallel=False, should_stop=stop)


def _cli(capsys, *args: str) -> str:
    assert main(list(args)) == 0
    return capsys.readouterr().out


def test_the_command_lines_json_and_table_of_a_long_session_are_run_sessions(capsys):
    """``simulate`` measures without traces: its JSON is run_session's JSON to the byte, its
    table run_session's table, for a session of many blocks with a divergence."""
    overrides = {"session.iterations": 30, "controller.law": "printed"}
    cfg: Config = scenario_config("paper-constant-force").with_overrides(overrides)
    sets = ["--set", "session.iterations=30", "--set", "controller.law=printed"]
    args = ["simulate", "--scenario", "paper-constant-force", *sets]
    got = json.loads(_cli(capsys, *args, "--json"))
    want = run_session(cfg)
    assert got == json.loads(json.dumps(want.to_dict(), allow_nan=False))
    assert got["runs"]["ilic"]["diverged_at"] == 17 and len(got["runs"]["ilic"]["iterations"]) == 16
    table = _cli(capsys, *args)
    from rehab_dashboard.cli.main import _print_table

    class Out(list[str]):
        def write(self, s: str) -> None:
            self.append(s)

    printed = Out()
    _print_table(want, printed)
    drop = lambda text: [x for x in text.splitlines() if not x.startswith("computed in")]  # noqa: E731
    assert drop(table) == drop("".join(printed))
    assert "diverged at iteration 17" in table
