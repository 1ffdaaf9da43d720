"""The command line: ``rehab-dashboard simulate | fuzzy | serve | ...``.

Every command exits 0 on success and 2 on bad input, printing one line that names the key, the
value and the allowed range, never a traceback. The dashboard's modules (viser, plotly) are
imported only by the commands that need them, so ``simulate`` starts quickly without them.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from rehab_dashboard._version import __version__
from rehab_dashboard.cli.common import (
    EXIT_BAD_INPUT,
    CommandError,
    add_config_arguments,
    check_outputs,
    config_from_args,
    declare_outputs,
)
from rehab_dashboard.core.config import Config, param_table
from rehab_dashboard.core.config.fields import cut_middle, printable
from rehab_dashboard.core.controllers import CONTROLLER_SPECS, CONTROLLERS
from rehab_dashboard.core.errors import RehabError
from rehab_dashboard.core.words import numbered

if TYPE_CHECKING:
    from rehab_dashboard.core.results import SessionMeasures, SessionResult

__all__ = ["add_config_arguments", "build_parser", "config_from_args", "main"]

log = logging.getLogger("rehab_dashboard")


# -- simulate --------------------------------------------------------------------------------------
def _fmt(v: Any, spec: str) -> str:
    if v is None:
        return "—"
    if isinstance(v, float) and not math.isfinite(v):
        return "nan"
    return format(v, spec)


_TABLE = [
    # (key, header, format)
    ("k", "k", "d"),
    ("force_rms", "F RMS", ".4f"),
    ("force_band", "F band", ".4f"),
    ("position_rms", "q RMS", ".5f"),
    ("speed_rms", "q̇ RMS", ".4f"),
    ("ttr", "TTR", ".3f"),
    ("mean_force", "F̄", ".3f"),
    ("epsilon", "ε", "+.3f"),
    ("target_amplitude", "A_k", ".3f"),
    ("energy", "E_k", ".4g"),
    ("peak_torque", "peak τ", ".1f"),
    ("torque_rms", "RMS τ", ".2f"),
    ("chatter", "chatter", ".3f"),
    ("saturation", "saturated", ".3f"),
    ("settling_time", "settle", ".3f"),
    ("overshoot_pct", "overshoot", ".1f"),
    ("sparc", "SPARC", ".3f"),
    ("ldlj", "LDLJ", ".2f"),
    ("path_length_ratio", "path ratio", ".4f"),
]


def _unit_label(key: str) -> str:
    """The unit printed under a column: the field's own, blank when it has none."""
    from rehab_dashboard.core.simulation import MIXED, metric_unit

    unit = metric_unit(key)
    return {"1": "", MIXED: "mixed"}.get(unit, unit)


def _print_table(result: Any, out: Any) -> None:
    cfg = result.config
    title = {n: s.heading.format(law=cfg.controller.law) for n, s in CONTROLLER_SPECS.items()}
    constant = cfg.exercise.target == "constant"
    hidden = set() if constant else {"settling_time", "overshoot_pct"}
    if cfg.robot.torque_max is None:
        hidden.add("saturation")
    cols = [c for c in _TABLE if c[0] not in hidden]
    units = [_unit_label(key) for key, _, _ in cols]
    widths = [max(len(h), len(u), 8) for (_, h, _), u in zip(cols, units, strict=True)]
    print(
        f"scenario {cfg.scenario}, seed {cfg.session.seed}, "
        f"{numbered(cfg.session.iterations, 'iteration')}, "
        f"target {cfg.exercise.target} {cfg.exercise.amplitude:g} N·m, "
        f"fuzzy adaptation {'on' if cfg.fuzzy.enabled else 'off'}"
        + (
            "" if cfg.robot.torque_max is None else f", actuator limit {cfg.robot.torque_max:g} N·m"
        ),
        file=out,
    )
    for name, run in result.runs.items():
        print(f"\n{title[name]}", file=out)
        print("  ".join(h.rjust(w) for (_, h, _), w in zip(cols, widths, strict=True)), file=out)
        print("  ".join(u.rjust(w) for u, w in zip(units, widths, strict=True)), file=out)
        for m in run.metrics:
            d = m.to_dict()
            cells = []
            for (key, _, spec), w in zip(cols, widths, strict=True):
                v = d[key]
                if key == "settling_time" and v is None:
                    cells.append("never".rjust(w))
                else:
                    cells.append(_fmt(v, spec).rjust(w))
            flags = []
            if m.spasm:
                flags.append("spasm")
            if m.learning_frozen:
                flags.append("learning frozen")
            if m.torque_limit_exceeded:
                flags.append(f"|τ| > {cfg.session.torque_limit:g} N·m")
            print("  ".join(cells) + ("  " + ", ".join(flags) if flags else ""), file=out)
        if run.diverged:
            print(f"  diverged at iteration {run.diverged_at}: the run stops there", file=out)
    if result.elapsed_s is not None:
        print(f"\ncomputed in {result.elapsed_s * 1000:.0f} ms", file=out)


def _jsonable(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def _show(value: Any) -> str:
    if value is None:
        return "none"
    if isinstance(value, tuple) and value and isinstance(value[0], str):
        return " ".join(value)
    if isinstance(value, tuple):
        return "[" + ", ".join(f"{v:g}" for v in value) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def _print_config(cfg: Config, out: Any) -> None:
    rows = param_table(cfg)
    kw = max(len(r.key) for r in rows)
    vals = [_show(r.value) for r in rows]
    vw = min(max(len(v) for v in vals), 40)
    uw = max(len(r.unit) for r in rows)
    aw = max(len(r.allowed) for r in rows)
    for r, v in zip(rows, vals, strict=True):
        v = cut_middle(v, 40)  # a long path keeps its file name
        line = f"{r.key:<{kw}}  {v:<{vw}}  {r.unit:<{uw}}  {r.allowed:<{aw}}  {r.label}: {r.help}"
        print(line, file=out)


def _cmd_simulate(args: argparse.Namespace) -> int:
    from rehab_dashboard.core.simulation import measure_session, run_session

    cfg = config_from_args(args, default_scenario="paper-variable-force")
    if args.show_config:
        if args.json:
            rows = [dict(vars(r), value=_jsonable(r.value)) for r in param_table(cfg)]
            json.dump(rows, sys.stdout, ensure_ascii=False)
            sys.stdout.write("\n")
        else:
            _print_config(cfg, sys.stdout)
        return 0
    for note in cfg.notes():
        print(f"rehab-dashboard: note: {note}", file=sys.stderr)
    controllers = CONTROLLERS if args.controller == "both" else (args.controller,)
    result: SessionResult | SessionMeasures
    if args.csv:
        from rehab_dashboard.library.export import write_csv_dir

        result = run_session(cfg, controllers)
        try:
            paths = write_csv_dir(result, args.csv)
        except OSError as exc:
            raise CommandError(f"--csv: cannot write to {args.csv!r}: {exc.strerror}") from None
        log.info("wrote %s", ", ".join(str(p) for p in paths))
    else:  # the table and the JSON read the measures alone, in memory that does not grow
        result = measure_session(cfg, controllers)
    if args.json:
        # one string, one write: json.dump would encode in Python and write every token alone
        text = json.dumps(result.to_dict(), allow_nan=False, default=_json_default)
        sys.stdout.write(text + "\n")
    else:
        _print_table(result, sys.stdout)
        if args.csv:
            print(f"CSV written to {args.csv}/", file=sys.stdout)
    return 0


def _json_default(o: Any) -> Any:
    raise TypeError(f"not JSON serialisable: {o!r}")


# -- main ----------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    """The parser of every command."""
    parser = argparse.ArgumentParser(
        prog="rehab-dashboard",
        description="Iterative learning impedance control of an upper-limb rehabilitation robot.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress to stderr")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser("simulate", help="run a session headless and print its metrics")
    add_config_arguments(p, default_scenario="paper-variable-force")
    p.add_argument("--controller", choices=(*CONTROLLERS, "both"), default="both")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--csv", metavar="DIR", help="write metrics and traces as CSV into DIR")
    p.add_argument("--show-config", action="store_true", help="print every key, value and range")
    p.set_defaults(func=_cmd_simulate)
    declare_outputs(p, csv="dir")

    from rehab_dashboard.cli import cohort, fuzzy, library, recorded, reports, serve, tune, twin

    fuzzy.add_parser(sub)

    serve.add_parser(sub)
    library.add_parsers(sub, print_table=_print_table)
    reports.add_parsers(sub)
    recorded.add_parser(sub)
    twin.add_parser(sub)
    cohort.add_parser(sub)
    tune.add_parser(sub)
    return parser


def _quiet_stdout() -> None:
    """Point standard output at the null device, so the interpreter's flush at exit finds no
    closed pipe to complain of."""
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, sys.stdout.fileno())
        os.close(null)
    except (OSError, ValueError):  # no file descriptor behind stdout (a caller's StringIO)
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``rehab-dashboard`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    # the process's own arguments when it is the command; None when called from Python with
    # argv (a command that starts itself again, serve --classroom, must not replace a caller)
    args.command_line = sys.argv[1:] if argv is None else None
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        check_outputs(args)
        code = int(args.func(args) or 0)
        sys.stdout.flush()  # a reader that closed the pipe early is met here, not at exit
        return code
    except RehabError as exc:  # every refusal: config, files, library, command
        print(f"rehab-dashboard: error: {printable(str(exc))}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # the reader took what it wanted (``| head``): nothing more to say
        _quiet_stdout()
        return 0
    except Exception as exc:
        if args.debug:
            raise
        print(
            f"rehab-dashboard: internal error: {type(exc).__name__}: {printable(str(exc))}",
            file=sys.stderr,
        )
        print("(run again with --debug for the traceback)", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
