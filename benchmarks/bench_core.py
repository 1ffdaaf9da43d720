"""Speed of the simulation core, each figure beside a baseline measured in the same run.

    python benchmarks/bench_core.py [--repeat N] [--json]

Medians over repeated runs in one process, and beside each the fastest repeat (on a shared
machine, the figure of a quiet moment); the machine's load average and the share of its CPU
time its host took for other machines (``_host.Stolen``) are printed with them, so on a shared
machine run it twice and compare figures of similar load:

- one 8-iteration ``paper-variable-force`` session of both controllers (16 000 RK4 steps at
  1 kHz) with every measure, the controllers on two threads (the default) and one after the
  other; baseline the plain numpy loop of ``tests/oracle.py``; target ≤ 4 ms; and the same
  session on the heap the simulation keeps (``core/libc``) and on glibc's first thresholds
  fixed, taking turns, with the page faults of each;
- the kernel: ns per RK4 step of one controller's iteration (``run_trial``); baseline the plain
  loop's; target ≤ 150 ns (1.2 ms per 8000-step controller run); and the kernel a cohort runs,
  16 runs of one controller side by side (``core/lanes``, with the design's measures of each
  iteration): ns per RK4 step of one run, beside the same runs one at a time
  (``run_iterations``, the same measures);
- the measures of one controller run (8 iterations: the design's measures, SPARC, LDLJ, the path
  length ratio); baseline the reference implementations of ``tests/test_smoothness_reference.py``
  (the full FFT as the authors' SPARC code takes it, scipy's filtfilt and numpy's gradient);
- the 101×101 fuzzy control surface, checked bit-identical on every run; baseline the same
  centroids on one core; target ≤ 10 ms;
- the first session in a fresh process (numba's cache warm); baseline a fresh interpreter that
  imports numpy and scipy; target ≤ 2 s;
- the same session through the command line, ``rehab-dashboard simulate --json``: the marginal
  cost of one 8-iteration session, from the fastest of seven runs of 8 and of 408 iterations
  (taking turns), in wall time and in CPU time (both threads'); baseline the in-process
  session; target ≤ 5 ms.
  A fresh process's start (about a second) varies by more than the 400 iterations cost on a
  shared machine, so the same command is also run in this process (its ``main``, the output
  to ``os.devnull``), the fastest of five runs of each.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _host import Stolen

ROOT = Path(__file__).resolve().parent.parent
TESTS = ROOT / "tests"


FASTEST: dict[str, float] = {}
"""The fastest of the repeats of each figure (what a quiet moment of a shared machine gives)."""


def median_time(fn: Callable[[], object], repeat: int, name: str = "") -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    if name:
        FASTEST[name] = min(times)
    return statistics.median(times)


def fresh(code: str) -> float:
    """Seconds a fresh interpreter reports for ``code`` (which prints them)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env=env)  # fmt: skip
    return float(out.stdout.strip())


FIRST_SESSION = (
    "import time; t0 = time.perf_counter();"
    "from rehab_dashboard import make_config, run_session;"
    "run_session(make_config('paper-variable-force'));"
    "print(time.perf_counter() - t0)"
)
CLI_PAIRS = 7
"""Runs of the command line of each length (8 and 408 iterations), taking turns."""
BARE = "import time; t0 = time.perf_counter(); import numpy, scipy; print(time.perf_counter() - t0)"


def cli_seconds(iterations: int) -> tuple[float, float, int]:
    """(wall, CPU) seconds and page faults of ``rehab-dashboard simulate --json`` for
    ``iterations`` iterations; the CPU time is the command's user + system time, both of its
    threads."""
    cmd = [sys.executable, "-m", "rehab_dashboard", "simulate", "--scenario",
           "paper-variable-force", "--json", "--set",
           f"session.iterations={iterations}"]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    return wall, cpu, after.ru_minflt - before.ru_minflt


def cli_in_process(iterations: int) -> tuple[float, float]:
    """(wall, CPU) seconds of the command line's ``main`` for ``simulate --json`` with
    ``iterations`` iterations in this process, its output to ``os.devnull``."""
    from rehab_dashboard.cli.main import main as cli_main

    argv = ["simulate", "--scenario", "paper-variable-force", "--json", "--set",
            f"session.iterations={iterations}"]  # fmt: skip
    with open(os.devnull, "w") as sink, contextlib.redirect_stdout(sink):
        c0, t0 = time.process_time(), time.perf_counter()
        cli_main(argv)
        return time.perf_counter() - t0, time.process_time() - c0


def machine() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return f"{line.split(':', 1)[1].strip()}, {os.cpu_count()} cores"
    except OSError:
        pass
    return f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores"


def kernel_calls(cfg: Any) -> list[tuple[Any, ...]]:
    """The arguments of every ``run_trial`` call of a session (the interpreter's loop)."""
    from rehab_dashboard.core import simulation

    calls: list[tuple[Any, ...]] = []
    original = simulation.run_trial

    def record(*a: Any) -> Any:
        calls.append(a)
        return original(*a)

    simulation.run_trial, simulation._COMPILED_LOOP = record, False  # type: ignore[assignment]
    try:
        simulation.run_session(cfg, parallel=False)
    finally:
        simulation.run_trial, simulation._COMPILED_LOOP = original, True
    return calls


def lanes_pair(repeat: int) -> tuple[float, float]:
    """(side by side, one at a time) seconds per RK4 step of one run: ILIC's and the
    traditional controller's 8 iterations of 16 patients of the benchmark cohort, with the
    design's measures, run 16 at a time (``core/lanes``) and one at a time."""
    import tomllib

    from bench_cohort import SPEC

    from rehab_dashboard.core.controllers import controller_spec
    from rehab_dashboard.core.session_batch import _run_batch
    from rehab_dashboard.core.session_parts import run_compiled, session_inputs
    from rehab_dashboard.core.simulation import _stack
    from rehab_dashboard.library.cohort import parse_spec, patient_config

    spec = parse_spec(tomllib.loads(SPEC.format(n=16)))
    cfgs = [patient_config(spec, i) for i in range(16)]
    shared = [session_inputs(c) for c in cfgs]
    stacks = [_stack(c, s) for c, s in zip(cfgs, shared, strict=True)]
    specs = [controller_spec(name) for name in ("ilic", "impedance")]
    steps = 2 * sum(c.session.iterations * s.t.size for c, s in zip(cfgs, shared, strict=True))

    def side_by_side() -> None:
        for cs in specs:
            _run_batch(cfgs, shared, cs)

    def one_at_a_time() -> None:
        for cs in specs:
            for c, s, st in zip(cfgs, shared, stacks, strict=True):
                run_compiled(c, cs, s, st)

    side_by_side()
    one_at_a_time()
    runs = max(3, repeat // 8)
    side = median_time(side_by_side, runs, "lanes") / steps
    alone = median_time(one_at_a_time, runs, "one at a time") / steps
    return side, alone


def heap_pair(cfg: Any, repeat: int) -> dict[str, Any]:
    """The session (two threads) on the heap the simulation keeps (``core/libc``) and, taking
    turns in blocks, on glibc's first thresholds fixed (128 KiB each; glibc left alone starts
    there and, in most processes, stays there for a session's blocks): the median [ms] and the
    page faults per session of each."""
    from rehab_dashboard import run_session
    from rehab_dashboard.core.libc import heap_thresholds, set_heap_thresholds

    kept = heap_thresholds()
    if kept is None:  # the environment's own thresholds, or not glibc: nothing to compare
        return {"kept_thresholds": None}
    times: dict[str, list[float]] = {"kept": [], "glibc": []}
    faults = {"kept": 0, "glibc": 0}
    block = max(repeat // 4, 5)
    try:
        for turn in range(8):
            name = "glibc" if turn % 2 else "kept"
            set_heap_thresholds(*(kept if name == "kept" else (128 * 1024, 128 * 1024)))
            run_session(cfg)
            before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
            for _ in range(block):
                t0 = time.perf_counter()
                run_session(cfg)
                times[name].append(time.perf_counter() - t0)
            faults[name] += resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before
    finally:
        set_heap_thresholds(*kept)
    runs = 4 * block
    return {
        "kept_thresholds": list(kept),
        "kept_ms": statistics.median(times["kept"]) * 1e3,
        "kept_faults": faults["kept"] / runs,
        "baseline_glibc_first_thresholds_ms": statistics.median(times["glibc"]) * 1e3,
        "baseline_faults": faults["glibc"] / runs,
        "ratio": statistics.median(times["glibc"]) / statistics.median(times["kept"]),
    }


def measures_pair(cfg: Any, repeat: int) -> tuple[float, float]:
    """(compiled, reference) seconds for the measures of one controller's 8 iterations."""
    import numpy as np
    from test_smoothness_reference import authors_sparc, reference_ldlj

    from rehab_dashboard import run_session
    from rehab_dashboard.core.dynamics import forward_kinematics, hand_motion, robot_array
    from rehab_dashboard.core.metrics import measure_trial
    from rehab_dashboard.core.smoothness import hand_smoothness_rows

    run = run_session(cfg).ilic
    traces = [it.trace for it in run.iterations]
    robot = robot_array(cfg.robot)
    q = np.stack([tr.q for tr in traces])
    qdot = np.stack([tr.qdot for tr in traces])
    t, qd = traces[0].t, traces[0].qd

    def design() -> None:
        for tr in traces:
            measure_trial(tr.t, tr.q, tr.qdot, tr.qd, tr.qd_dot, tr.F, tr.Fkd, tr.tau,
                          tr.saturated, constant_target=False)  # fmt: skip

    def compiled() -> None:
        design()
        hand_smoothness_rows(t, q, qdot, qd, robot)

    def reference() -> None:
        design()
        _, desired = forward_kinematics(qd, robot)
        wanted = np.sum(np.linalg.norm(np.diff(desired, axis=0), axis=1))
        for tr in traces:
            hand, v = hand_motion(tr.q, tr.qdot, robot)
            authors_sparc(np.linalg.norm(v, axis=1), 1000.0)
            reference_ldlj(v, 0.001)
            np.sum(np.linalg.norm(np.diff(hand, axis=0), axis=1)) / wanted

    compiled()
    reference()
    return median_time(compiled, repeat, "measures"), median_time(reference, max(3, repeat // 5))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=40, help="runs of each compiled figure")
    ap.add_argument("--plain-repeat", type=int, default=3, help="runs of the plain loop")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args()

    sys.path.insert(0, str(TESTS))  # the tests' oracle and references are the baselines
    import numpy as np
    from oracle import plain_session

    from rehab_dashboard import make_config, run_session
    from rehab_dashboard.core.kernel import run_trial
    from rehab_dashboard.core.recovery import centroid, control_surface

    load_start = os.getloadavg()
    stolen = Stolen()
    fresh(FIRST_SESSION)  # fill numba's cache if this is the first run of the checkout
    first = statistics.median(fresh(FIRST_SESSION) for _ in range(3))
    bare = statistics.median(fresh(BARE) for _ in range(3))

    cfg = make_config("paper-variable-force")
    run_session(cfg)
    session = median_time(lambda: run_session(cfg), args.repeat, "session")
    serial = median_time(lambda: run_session(cfg, parallel=False), args.repeat, "serial")
    heap = heap_pair(cfg, args.repeat)
    t0 = time.perf_counter()
    for _ in range(args.plain_repeat):
        plain_session(cfg, "ilic")
        plain_session(cfg, "impedance")
    plain = (time.perf_counter() - t0) / args.plain_repeat

    calls = kernel_calls(cfg)
    steps = sum(a[6].shape[0] for a in calls)
    kernel = median_time(lambda: [run_trial(*a) for a in calls], args.repeat, "kernel") / steps
    plain_step = plain / steps

    side, alone = lanes_pair(args.repeat)

    measures, measures_ref = measures_pair(cfg, args.repeat)

    control_surface(101)
    z0 = control_surface(101)[2]
    same = True

    def surface_once() -> None:
        nonlocal same
        same = same and bool(np.array_equal(control_surface(101)[2], z0))

    surface = median_time(surface_once, args.repeat, "surface")
    run_serially = centroid.PARALLEL_POINTS
    centroid.PARALLEL_POINTS = 10**9  # the same centroids on one core
    try:
        surface_serial = median_time(lambda: control_surface(101), max(5, args.repeat // 4))
        same = same and bool(np.array_equal(control_surface(101)[2], z0))
    finally:
        centroid.PARALLEL_POINTS = run_serially

    cli_seconds(8)
    # the fastest of seven runs each, the two lengths taking turns: a difference of two medians
    # is swamped by a shared machine, and turns keep a slow minute from falling on one length
    pairs = [(cli_seconds(8), cli_seconds(408)) for _ in range(CLI_PAIRS)]
    runs8, runs408 = [p[0] for p in pairs], [p[1] for p in pairs]
    short, long = min(r[0] for r in runs8), min(r[0] for r in runs408)
    marginal = (long - short) / 50
    marginal_cpu = (min(r[1] for r in runs408) - min(r[1] for r in runs8)) / 50
    faults = [int(statistics.median(r[2] for r in runs)) for runs in (runs8, runs408)]
    cli_in_process(8)
    here8 = [cli_in_process(8) for _ in range(5)]
    here408 = [cli_in_process(408) for _ in range(5)]
    here = (min(r[0] for r in here408) - min(r[0] for r in here8)) / 50
    here_cpu = (min(r[1] for r in here408) - min(r[1] for r in here8)) / 50

    figures: dict[str, Any] = {
        "machine": machine(),
        "load_average": {
            "start": [round(x, 2) for x in load_start],
            "end": [round(x, 2) for x in os.getloadavg()],
        },
        "stolen_percent": stolen.percent(),
        "statistic": "median of the repeats; fastest_* the fastest repeat",
        "session_ms": {
            "two_threads": session * 1e3,
            "one_thread": serial * 1e3,
            "fastest_two_threads": FASTEST["session"] * 1e3,
            "fastest_one_thread": FASTEST["serial"] * 1e3,
            "baseline_plain_numpy_ms": plain * 1e3,
            "ratio": plain / session,
            "target_ms": 4.0,
            "heap": heap,
        },
        "kernel_ns_per_step": {
            "compiled": kernel * 1e9,
            "per_8000_step_run_ms": kernel * 8e6,
            "fastest": FASTEST["kernel"] / steps * 1e9,
            "baseline_plain_numpy": plain_step * 1e9,
            "ratio": plain_step / kernel,
            "target": 150.0,
        },
        "kernel_side_by_side_ns_per_step": {
            "sixteen_runs_side_by_side": side * 1e9,
            "baseline_one_run_at_a_time": alone * 1e9,
            "ratio": alone / side,
        },
        "measures_ms_per_controller_run": {
            "compiled": measures * 1e3,
            "fastest": FASTEST["measures"] * 1e3,
            "baseline_reference_code": measures_ref * 1e3,
            "ratio": measures_ref / measures,
        },
        "surface_101_ms": {
            "parallel": surface * 1e3,
            "fastest": FASTEST["surface"] * 1e3,
            "baseline_one_core": surface_serial * 1e3,
            "ratio": surface_serial / surface,
            "bit_identical_every_run": same,
            "runs": args.repeat + max(5, args.repeat // 4) + 2,
            "target_ms": 10.0,
        },
        "first_session_fresh_process_s": {
            "compiled": first,
            "baseline_bare_interpreter": bare,
            "ratio": first / bare,
            "target_s": 2.0,
        },
        "cli_marginal_ms_per_session": {
            "cli": marginal * 1e3,
            "cli_cpu": marginal_cpu * 1e3,
            "runs_s": [short, long],
            "page_faults": faults,
            "in_this_process": here * 1e3,
            "in_this_process_cpu": here_cpu * 1e3,
            "baseline_in_process": session * 1e3,
            "ratio": marginal / session,
            "target_ms": 5.0,
        },
    }
    if args.json:
        print(json.dumps(figures, indent=2))
        return
    f = figures
    print(f"{f['machine']}; load average {f['load_average']['start']} -> "
          f"{f['load_average']['end']}; {stolen.text()}")  # fmt: skip
    s = f["session_ms"]
    print("session, 8 iterations x 2 controllers (16 000 steps, RK4 1 kHz), every measure")
    print(
        f"  two threads          {s['two_threads']:9.2f} ms   (target <= 4 ms; fastest "
        f"{s['fastest_two_threads']:.2f} ms)"
    )
    print(
        f"  one thread           {s['one_thread']:9.2f} ms   "
        f"(fastest {s['fastest_one_thread']:.2f} ms)"
    )
    print(f"  plain numpy loop     {s['baseline_plain_numpy_ms']:9.1f} ms   (baseline), "
          f"ratio {s['ratio']:.0f} x")  # fmt: skip
    hp = s["heap"]
    if hp["kept_thresholds"] is None:
        print("  heap: not set (the environment's own thresholds, or not glibc; no comparison)")
    else:
        print(f"  heap kept (taking turns) {hp['kept_ms']:5.2f} ms, {hp['kept_faults']:.0f} page "
              f"faults a session; glibc's first thresholds fixed "
              f"{hp['baseline_glibc_first_thresholds_ms']:.2f} ms, {hp['baseline_faults']:.0f} "
              f"faults (baseline), ratio {hp['ratio']:.2f} x")  # fmt: skip
    k = f["kernel_ns_per_step"]
    print(f"kernel {k['compiled']:.0f} ns per RK4 step (fastest {k['fastest']:.0f} ns; "
          f"{k['per_8000_step_run_ms']:.2f} ms per "
          f"8000-step run; target <= 150 ns); plain loop {k['baseline_plain_numpy']:.0f} ns, "
          f"ratio {k['ratio']:.0f} x")  # fmt: skip
    lk = f["kernel_side_by_side_ns_per_step"]
    print(f"  16 runs side by side, with the design's measures (a cohort's): "
          f"{lk['sixteen_runs_side_by_side']:.0f} ns per RK4 step of a run; one run at a time "
          f"{lk['baseline_one_run_at_a_time']:.0f} ns, ratio {lk['ratio']:.2f} x")  # fmt: skip
    m = f["measures_ms_per_controller_run"]
    print(f"measures of one controller run (8 iterations) {m['compiled']:.2f} ms; reference "
          f"code {m['baseline_reference_code']:.2f} ms, ratio {m['ratio']:.1f} x")  # fmt: skip
    u = f["surface_101_ms"]
    print(f"101x101 control surface {u['parallel']:.2f} ms (target <= 10 ms; fastest "
          f"{u['fastest']:.2f} ms), bit-identical on "
          f"every run: {u['bit_identical_every_run']}; one core {u['baseline_one_core']:.2f} ms, "
          f"ratio {u['ratio']:.2f} x")  # fmt: skip
    r = f["first_session_fresh_process_s"]
    print(
        f"first session in a fresh process (cache warm) {r['compiled']:.2f} s (target <= 2 s); "
        f"bare interpreter with numpy and scipy {r['baseline_bare_interpreter']:.2f} s"
    )
    c = f["cli_marginal_ms_per_session"]
    print(f"command line, marginal per 8-iteration session {c['cli']:.2f} ms wall, "
          f"{c['cli_cpu']:.2f} ms CPU of both threads (target <= 5 ms; fastest runs of 8 and 408 "
          f"iterations: {c['runs_s'][0]:.2f} s, {c['runs_s'][1]:.2f} s; page faults "
          f"{c['page_faults'][0]} and {c['page_faults'][1]}); in-process "
          f"{c['baseline_in_process']:.2f} ms, ratio {c['ratio']:.2f} x")  # fmt: skip
    print(f"  the same command in this process {c['in_this_process']:.2f} ms wall, "
          f"{c['in_this_process_cpu']:.2f} ms CPU (fastest of five runs each)")  # fmt: skip


if __name__ == "__main__":
    main()
