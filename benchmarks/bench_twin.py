"""The patient twin: does the fit give back a known patient, and how fast.

    python benchmarks/bench_twin.py [--cases 50] [--repeat 5]

Fits a twin (stiffness, damping, range of motion, effort) to each of ``--cases`` synthetic
recordings made by the package from known parameters (``synthetic_case``: recovery levels 0.2
to 1, constant and sinusoidal targets, stiffness 15–60 N·m/rad and damping 0.2–1 N·m·s/rad
drawn, encoder noise 0.001 rad, the disturbance on, 12 repetitions at 1 kHz) and prints:
- per parameter, how often its 95 % interval holds the true value among the cases in which the
  fit calls it identifiable (target ≥ 90 %), how often it is called identifiable, and the
  median relative half-width of its interval (how narrow);
- the fraction of cases in which every identifiable parameter is inside its interval at once;
- the median time of one fit of a 12-repetition recording (numba warm), target ≤ 2 s on one
  core, against the same least squares with scipy's finite-difference Jacobian on every raw
  sample (the baseline), and the ratio;
- the first fit in a fresh process (numba's on-disk cache warm, loading included).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=50)
    ap.add_argument("--repeat", type=int, default=5, help="timed fits")
    args = ap.parse_args()

    from rehab_dashboard.core.config import Config
    from rehab_dashboard.library.twin import DEFAULT_FIT, fit_twin
    from rehab_dashboard.library.twin_synth import synthetic_case

    keys = DEFAULT_FIT
    inside = {k: 0 for k in keys}
    told = {k: 0 for k in keys}
    widths: dict[str, list[float]] = {k: [] for k in keys}
    all_in = 0
    for i in range(args.cases):
        _, rec, truth = synthetic_case(i)
        fit = fit_twin(rec, Config(), keys=keys)
        ok = True
        for k in fit.identifiable:
            e = fit.estimate(k)
            told[k] += 1
            hit = e.low <= truth[k] <= e.high
            inside[k] += hit
            ok &= hit
            widths[k].append((e.high - e.value) / abs(truth[k]))
        all_in += ok
    n = args.cases
    print(f"{n} synthetic recordings, 12 repetitions each at 1 kHz; fit of {', '.join(keys)}")
    print(f"{'parameter':<12} {'coverage':>10} {'identifiable':>13} {'median rel. half-width':>23}")
    for k in keys:
        cover = inside[k] / told[k] if told[k] else float("nan")
        med = statistics.median(widths[k]) if widths[k] else float("nan")
        print(f"{k:<12} {cover:>9.1%} {told[k]:>7}/{n:<5} {med:>22.3%}")
    print(f"every identifiable parameter inside at once: {all_in}/{n} = {all_in / n:.1%}")

    _, rec, _ = synthetic_case(0)
    fit_twin(rec, Config(), keys=keys)  # numba warm
    times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        fit_twin(rec, Config(), keys=keys)
        times.append(time.perf_counter() - t0)
    fast = statistics.median(times)
    base = baseline_seconds(rec, keys)
    print(f"fit of one 12-repetition recording: {fast:.3f} s (target ≤ 2 s); "
          f"baseline (finite-difference Jacobian, every raw sample) {base:.3f} s; "
          f"ratio {base / fast:.1f}×")  # fmt: skip
    print(f"first fit in a fresh process (imports and numba's cached code loaded): "
          f"{first_fit_seconds():.2f} s")  # fmt: skip


def first_fit_seconds() -> float:
    code = (
        "import time; t0 = time.perf_counter();"
        "from rehab_dashboard.library.twin_synth import synthetic_case;"
        "from rehab_dashboard.library.twin import fit_twin;"
        "from rehab_dashboard.core.config import Config;"
        "_, rec, _ = synthetic_case(0); t1 = time.perf_counter();"
        "fit_twin(rec, Config()); print(time.perf_counter() - t1)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def baseline_seconds(rec: object, keys: tuple[str, ...]) -> float:
    """The same fit the plain way: scipy's 2-point Jacobian, every raw sample, no start."""
    from scipy.optimize import least_squares

    from rehab_dashboard.core.config import Config
    from rehab_dashboard.library.recorded_target import recorded_target
    from rehab_dashboard.library.twin_model import model_torque, prepare

    cfg = Config()
    reps = prepare(rec, cfg, recorded_target(rec, cfg), block_s=None)  # type: ignore[arg-type]

    def fun(x: np.ndarray) -> np.ndarray:
        return np.concatenate([(model_torque(r, keys, x) - r.F).ravel() for r in reps])

    t0 = time.perf_counter()
    least_squares(fun, np.array([30.0, 0.5, 0.99, 0.99]), bounds=([0, 0, 0, 0], [1e4, 1e3, 1.5, 2]))
    return time.perf_counter() - t0


if __name__ == "__main__":
    main()
