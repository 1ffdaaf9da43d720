"""Speed of a cohort run: 10⁴ patients, both controllers, 8 iterations each.

    python benchmarks/bench_cohort.py [--patients N] [--workers W] [--skip MODE ...]

Prints, measured in this run, wall time and CPU time side by side. The CPU time (user + system of
this process and of its worker processes, ``resource.getrusage``) does not count the time other
programs hold the cores, which the wall time does: on a loaded machine the wall figures are bound
by the load (the load average is printed with them, and the share of the CPU time the virtual
machine's host took for other machines, ``_host.Stolen``, which the load average does not show)
and the CPU figures are the ones to compare. CPU time still grows somewhat under load (shared
caches and hyper-threads), so compare CPU figures taken at similar loads:

- the baseline: ms per patient (both controllers, 8 iterations) in this process, one core, beside
  the same patients one session at a time (``session_metrics``, no runs side by side), and
  where one patient's CPU time goes (the compiled iterations: kernel and design's measures;
  the smoothness measures; the rest);
- ``local`` with worker processes and with threads (the kernel releases the GIL): wall time, ms
  per patient, CPU ms per patient and the wall time the CPU time gives on W idle cores, and the
  speed-up over the one-core baseline; target ≤ 20 s for 10⁴ patients on 2 cores, i.e.
  ≤ ~4 ms per patient per core;
- ``dask`` (a LocalCluster of W single-threaded workers), and its ratio to ``local``;
  target ≤ 1.3×;
- the command's fixed cost: ``rehab-dashboard cohort`` on a one-patient spec in a fresh process
  (start-up, imports, numba cache load, worker start, writing the outputs and the report).
"""

from __future__ import annotations

import argparse
import io
import os
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _host import Stolen

SPEC = """
name = "benchmark"
scenario = "paper-variable-force"
n = {n}
seed = 1
[set]
"session.iterations" = 8
[vary]
"limb.recovery" = {{ dist = "uniform", low = 0.2, high = 1.0 }}
"limb.stiffness" = {{ dist = "normal", mean = 30, std = 8, low = 5, high = 60 }}
"""


def cpu_seconds() -> float:
    """User + system CPU time of this process and of its finished (waited-for) children."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


_LAST: dict[str, float | None] = {"stolen": None}
"""The stolen share of the CPU [%] during the last :func:`timed` call."""


def load() -> str:
    """The load average and the share of the CPU the host took during the last timed call."""
    p = _LAST["stolen"]
    return f"load {os.getloadavg()[0]:.1f}, stolen {'?' if p is None else f'{p:.0f} %'}"


def timed(fn: Callable[[], object]) -> tuple[float, float]:
    """(wall, CPU) seconds of ``fn()``."""
    stolen = Stolen()
    c, t = cpu_seconds(), time.perf_counter()
    fn()
    wall, cpu = time.perf_counter() - t, cpu_seconds() - c
    _LAST["stolen"] = stolen.percent()
    return wall, cpu


def kernel_share(spec: object, patients: range) -> tuple[float, float, float]:
    """CPU seconds per patient spent in the compiled iterations (the kernel and the design's
    measures, one run at a time or side by side), in the smoothness measures (SPARC, LDLJ, path
    length ratio) and in the interpreter's loop of a fuzzy-adapted ILIC (the kernel and measures
    of its iterations)."""
    from rehab_dashboard.core import session_batch, session_parts, simulation
    from rehab_dashboard.library.cohort import run_patients

    spent = {"iterations": 0.0, "lanes": 0.0, "smoothness": 0.0, "adapted": 0.0}
    # the names the session calls, in the modules that call them, replaced by timed wrappers
    names = {"iterations": (vars(session_parts), "run_iterations"),
             "lanes": (vars(session_batch), "run_lanes"),
             "smoothness": (vars(session_parts), "hand_smoothness_rows"),
             "adapted": (vars(simulation), "run_trial")}  # fmt: skip
    originals: dict[str, Callable[..., object]] = {k: m[v] for k, (m, v) in names.items()}

    def wrap(kind: str) -> Callable[..., object]:
        fn = originals[kind]

        def timed_call(*a: object, **kw: object) -> object:
            t = time.process_time()
            try:
                return fn(*a, **kw)
            finally:
                spent[kind] += time.process_time() - t

        return timed_call

    for kind, (module, name) in names.items():
        module[name] = wrap(kind)
    try:
        run_patients(spec, patients)  # type: ignore[arg-type]
    finally:
        for kind, (module, name) in names.items():
            module[name] = originals[kind]
    compiled = spent["iterations"] + spent["lanes"]
    return tuple(v / len(patients) for v in (compiled, spent["smoothness"], spent["adapted"]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--patients", type=int, default=10_000)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--baseline", type=int, default=200, help="patients of the one-core baseline")
    ap.add_argument("--skip", nargs="*", default=[], choices=["threads", "dask", "command"])
    ap.add_argument("--json", action="store_true", help="print one JSON object at the end")
    args = ap.parse_args()
    figures: dict[str, object] = {"load_start": os.getloadavg()[0], "cores": os.cpu_count()}

    import tomllib

    from rehab_dashboard.library.cohort import parse_spec, run_patients
    from rehab_dashboard.library.cohort_run import run_cohort

    spec = parse_spec(tomllib.loads(SPEC.format(n=args.patients)))
    run_patients(spec, [0])  # load the kernel
    base = range(args.baseline)
    wall, cpu = timed(lambda: run_patients(spec, base))
    per, per_cpu = wall / args.baseline, cpu / args.baseline
    from rehab_dashboard.core.simulation import session_metrics
    from rehab_dashboard.library.cohort import patient_config

    def one_at_a_time() -> None:
        for i in base:
            session_metrics(patient_config(spec, i), spec.controllers)

    _, single_cpu = timed(one_at_a_time)
    iterations, smooth, adapted = kernel_share(spec, base)
    n, w = spec.patients, args.workers
    print(
        f"cohort of {n} patients, both controllers, 8 iterations, {w} workers, "
        f"{os.cpu_count()} cores; wall time (bound by the load) and CPU time"
    )
    print(f"baseline, one core in this process   wall {per * 1e3:6.2f} ms per patient, "
          f"CPU {per_cpu * 1e3:6.2f} ms  (→ {per_cpu * n / w:6.1f} s for {n} on {w} idle "
          f"cores)  [{load()}]")  # fmt: skip
    print(f"  the same patients one session at a time, no runs side by side: CPU "
          f"{single_cpu / args.baseline * 1e3:6.2f} ms per patient, ratio "
          f"{single_cpu / cpu:4.2f}×")  # fmt: skip
    figures["one_session_at_a_time_cpu_ms_per_patient"] = single_cpu / args.baseline * 1e3
    rest = per_cpu - iterations - smooth - adapted
    half = iterations / 2 * 1e3
    print(f"  of its CPU: compiled iterations {iterations * 1e3:5.2f} ms ({half:4.2f}"
          f" ms per 8000-step controller run, with the design's measures), smoothness "
          f"{smooth * 1e3:5.2f} ms, fuzzy-adapted runs {adapted * 1e3:5.2f} ms, the rest "
          f"{rest * 1e3:5.2f} ms")  # fmt: skip
    figures["baseline_one_core"] = {
        "wall_ms_per_patient": per * 1e3,
        "cpu_ms_per_patient": per_cpu * 1e3,
        "cpu_iterations_ms": iterations * 1e3,
        "cpu_smoothness_ms": smooth * 1e3,
        "cpu_rest_ms": rest * 1e3,
        "load": os.getloadavg()[0],
        "stolen_percent": _LAST["stolen"],
    }

    def run(**kw: object) -> tuple[float, float]:
        def go() -> None:
            table = run_cohort(spec, workers=w, quiet=True, stream=io.StringIO(), **kw)  # type: ignore[arg-type]
            assert table["patient"].nunique() == n

        return timed(go)

    results = {}
    modes = [m for m in ("processes", "threads") if m not in args.skip]
    for mode in modes:
        dt, cpu = run(local_mode=mode)
        results[mode] = dt
        figures[f"local_{mode}"] = {
            "wall_s": dt,
            "patients": n,
            "cpu_ms_per_patient": cpu / n * 1e3,
            "speed_up_over_baseline": per * n / dt,
            "target_s": 20.0 * n / 10_000,
            "load": os.getloadavg()[0],
            "stolen_percent": _LAST["stolen"],
        }
        print(f"local, {mode:<9}   wall {dt:7.1f} s  {dt / n * 1e3:6.2f} ms per patient  "
              f"speed-up {per * n / dt:4.2f}×;  CPU {cpu / n * 1e3:6.2f} ms per patient "
              f"(→ {cpu / w:6.1f} s on {w} idle cores)  [{load()}]  "
              "(target ≤ 20 s for 10⁴)")  # fmt: skip
    best = min(results, key=lambda k: results[k])
    print(f"faster local mode: {best} ({results[best]:.1f} s)")
    if "dask" not in args.skip:
        dt, cpu = run(scheduler="dask")
        figures["dask"] = {
            "wall_s": dt,
            "ratio_to_local": dt / results[best],
            "load": os.getloadavg()[0],
            "stolen_percent": _LAST["stolen"],
        }
        print(f"dask LocalCluster, {w} workers  wall {dt:7.1f} s  {dt / n * 1e3:6.2f} ms per "
              f"patient  ratio to local {dt / results[best]:4.2f}×;  CPU {cpu / n * 1e3:6.2f} "
              f"ms per patient  [{load()}]  (target ≤ 1.3×)")  # fmt: skip

    if "command" not in args.skip:
        with tempfile.TemporaryDirectory() as tmp:
            one = Path(tmp) / "one.toml"
            one.write_text(SPEC.format(n=1), encoding="utf-8")
            cmd = [sys.executable, "-m", "rehab_dashboard", "cohort", str(one), "--out",
                   f"{tmp}/out", "--quiet", "--workers", str(w)]  # fmt: skip
            fixed, cpu = timed(lambda: subprocess.run(cmd, check=True, capture_output=True))
        figures["command_fixed_cost_s"] = fixed
        print(f"command's fixed cost (1 patient, fresh process)  wall {fixed:6.2f} s, "
              f"CPU {cpu:6.2f} s  [{load()}]")  # fmt: skip
    if args.json:
        import json

        print(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
