"""``rehab-dashboard fuzzy``: evaluate the fuzzy rules at a point or on a grid, export a .fis.

With the design's 5×5 system the inputs are the normalised x_T, x_F ∈ [-1, 1] and the output Δε
(design section 9). With any other system (``--fis FILE`` of another shape, the config's
``fuzzy.system``), ``--point X Y`` is MATLAB's ``evalfis([X Y], fis)``: X and Y in the file's own
units, clipped to its input ranges with one line saying so; ``--surface N`` is the grid over those
ranges.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

from rehab_dashboard.cli.common import add_config_arguments, config_from_args, declare_outputs
from rehab_dashboard.core.config import ConfigError

__all__ = ["add_parser"]


def add_parser(subparsers: Any) -> None:
    """Register ``fuzzy`` on the ``rehab-dashboard`` command line."""
    p = subparsers.add_parser(
        "fuzzy", help="evaluate the fuzzy rules: a point or the control surface"
    )
    add_config_arguments(p, default_scenario=None)
    what = p.add_mutually_exclusive_group()
    what.add_argument("--surface", type=int, default=11, metavar="N", help="N×N grid (default 11)")
    what.add_argument("--point", type=float, nargs=2, metavar=("X_T", "X_F"), help="one point")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--fis", metavar="PATH", help="read the system from a MATLAB .fis")
    p.add_argument("--export-fis", metavar="PATH", help="write the system as a MATLAB .fis")
    p.set_defaults(func=_cmd_fuzzy)
    declare_outputs(p, export_fis="file")


def _zero(v: float) -> float:
    return 0.0 if abs(v) < 5e-13 else v + 0.0  # + 0.0: no "-0" printed


def _cmd_fuzzy(args: argparse.Namespace) -> int:
    if args.fis:
        args.set = [f"fuzzy.fis={args.fis}", *args.set]
    cfg = config_from_args(args, default_scenario=None)
    if args.export_fis:
        from rehab_dashboard.library.fis import write_fis

        path = write_fis(cfg.fuzzy, args.export_fis)
        print(f"wrote {path}", file=sys.stderr if args.json else sys.stdout)
        if args.point is None and not args.json:
            return 0
    for note in cfg.notes():
        print(f"rehab-dashboard: note: {note}", file=sys.stderr)
    if cfg.fuzzy.system:
        return _general(args, cfg)
    return _design(args, cfg)


def _design(args: argparse.Namespace, cfg: Any) -> int:
    import numpy as np

    from rehab_dashboard.core.recovery import control_surface, evaluate

    rules = cfg.fuzzy.rules
    if args.point is not None:
        xt, xf = args.point
        for name, v in (("x_t", xt), ("x_f", xf)):
            if not math.isfinite(v) or abs(v) > 1:
                raise ConfigError(f"--point {name}: {v!r} is out of range; allowed: [-1, 1]")
        value = _zero(float(evaluate(xt, xf, rules, terms=cfg.fuzzy)))
        if args.json:
            print(json.dumps({"x_t": xt, "x_f": xf, "delta_epsilon": value, "rules": rules}))
        else:
            print(f"Δε({xt:g}, {xf:g}) = {value:+.6f}")
        return 0
    n = _grid(args.surface)
    xs, ys, z = control_surface(n, rules, terms=cfg.fuzzy)
    z = np.where(np.abs(z) < 5e-13, 0.0, z)  # print 0, never -0.000
    if args.json:
        data = {
            "x_f": [float(v) for v in xs],
            "x_t": [float(v) for v in ys],
            "delta_epsilon": [[float(v) for v in row] for row in z],
            "rules": list(rules),
        }
        print(json.dumps(data))
        return 0
    print("Δε: rows x_T = normalised ΔTTR (top = +1), columns x_F = normalised ΔF̄ (left = −1)")
    print("x_T \\ x_F " + " ".join(f"{v:+6.2f}" for v in xs))
    for i in range(n - 1, -1, -1):
        print(f"{ys[i]:+9.2f} " + " ".join(f"{v:+6.3f}" for v in z[i]))
    return 0


def _grid(n: int) -> int:
    if n < 2 or n > 1001:
        raise ConfigError(f"--surface: {n} is out of range; allowed: [2, 1001]")
    return n


def _general(args: argparse.Namespace, cfg: Any) -> int:
    from rehab_dashboard.core.recovery import evaluate_system, system_of, system_surface

    s = system_of(cfg.fuzzy)
    a, b = s.inputs[0], s.inputs[1]
    if args.point is not None:
        x1, x2 = args.point
        for var, v in ((a, x1), (b, x2)):
            if not math.isfinite(v):
                raise ConfigError(f"--point {var.name}: {v!r} is not a finite number")
            lo, hi = var.range
            if not lo <= v <= hi:
                print(
                    f"rehab-dashboard: note: {var.name} = {v:g} is outside its range "
                    f"[{lo:g} {hi:g}]: clipped to {min(max(v, lo), hi):g}, as evalfis does",
                    file=sys.stderr,
                )
        value = _zero(float(evaluate_system(s, x1, x2)))
        if args.json:
            print(json.dumps({"inputs": [x1, x2], "output": value, "type": s.type, "name": s.name}))
        else:
            print(f"{s.output.name}({a.name}={x1:g}, {b.name}={x2:g}) = {value:.10g}")
        return 0
    n = _grid(args.surface)
    xs, ys, z = system_surface(s, n)
    if args.json:
        data = {
            "input1": [float(v) for v in ys],
            "input2": [float(v) for v in xs],
            "output": [[_zero(float(v)) for v in row] for row in z],
        }
        print(json.dumps(data))
        return 0
    print(f"{s.output.name}: rows {a.name} (top = {a.range[1]:g}), columns {b.name}")
    print(f"{'':>10} " + " ".join(f"{v:>9.4g}" for v in xs))
    for i in range(n - 1, -1, -1):
        print(f"{ys[i]:>10.4g} " + " ".join(f"{_zero(float(v)):>9.4g}" for v in z[i]))
    return 0
