"""05 · The figures of the paper's two experiments, measured: what reproduces and what does not.

Prints the measures the paper reports in its section 4 (force error, force band, position error,
settling time, overshoot), for ILIC and for traditional impedance control, the spread of the
traditional band over ten seeds, the printed law's growth of σ̂, and how the band depends on the
limb's stiffness (a passive limb, stiffness 10 and 300 N·m/rad).
"""

import numpy as np

import rehab_dashboard as rd

var = rd.run_session(rd.make_config("paper-variable-force"))
il, im = var.ilic, var.impedance
f, p = il.metric("force_rms"), il.metric("position_rms")
print("sinusoidal target (paper-variable-force, seed 0)")
print(f"  ILIC force RMS k=1 -> 8        {f[0]:.3f} -> {f[-1]:.3f} N·m")
print(f"  ILIC force band k=8            ±{il.metric('force_band')[-1]:.3f} N·m")
print(f"  traditional force band k=8     ±{im.metric('force_band')[-1]:.3f} N·m")
print(f"  ILIC position RMS k=1 -> 8     {p[0]:.5f} -> {p[-1]:.5f} rad")
bands = [
    rd.run_session(
        rd.make_config("paper-variable-force", session__seed=s), ["impedance"]
    ).impedance.metric("force_band")[-1]
    for s in range(10)
]
print(f"  traditional band over seeds 0-9: {min(bands):.2f} - {max(bands):.2f} N·m")

const = rd.run_session(rd.make_config("paper-constant-force"))
last, trad = const.ilic.metrics[-1], const.impedance.metrics[-1]
print("constant target (paper-constant-force, seed 0)")
print(f"  ILIC settling / overshoot k=8  {last.settling_time:.3f} s / {last.overshoot_pct:.1f} %")
settle = "never settles" if trad.settling_time is None else f"{trad.settling_time:.3f} s"
print(f"  traditional k=8                {settle}, force RMS {trad.force_rms:.2f} N·m")

for name in ("paper-variable-force", "paper-constant-force"):
    printed = rd.run_session(
        rd.make_config(name, controller__law="printed"), ["ilic"]
    ).ilic.iterations
    sig = [float(it.trace.sigma.max()) for it in printed]
    peak = max(float(np.abs(it.trace.tau).max()) for it in printed)
    print(f"printed law, {name}: max σ̂ per iteration {sig[0]:.0f} -> {sig[-1]:.0f}, "
          f"peak |τ| {peak:.0f} N·m")  # fmt: skip

for k in (10, 300):
    cfg = rd.make_config("paper-variable-force", limb__effort=0.0, limb__stiffness=k)
    band = rd.run_session(cfg, ["ilic"]).ilic.metric("force_band")[-1]
    print(f"passive limb, stiffness {k:3d} N·m/rad: ILIC band k=8 ±{band:.2f} N·m")
