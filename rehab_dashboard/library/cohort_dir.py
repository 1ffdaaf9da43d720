"""A cohort's directory: the chunk files of finished patients, the manifest, the table.

``DIR/chunks/p<first>-<last>.parquet`` holds the rows of one chunk (written to a file without a
name that gets its name once whole, so a chunk file is whole or absent and a killed run leaves no
temporary file); ``manifest.json`` the spec as parsed (and the mark of a folder a cohort run made:
only such a folder is continued, and only a new or empty one is started in); ``spec.toml``
the spec as given; ``cohort.parquet`` and ``cohort.csv`` the table once every patient is done.
The run that fills it is :func:`rehab_dashboard.library.cohort_run.run_cohort`.
"""

from __future__ import annotations

import contextlib
import json
import re
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import IO, Any

import pandas as pd

from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.core.config.fields import echo
from rehab_dashboard.library import files
from rehab_dashboard.library.cohort import CohortSpec, metric_columns, run_patients

__all__ = [
    "MANIFEST",
    "MAX_MANIFEST_BYTES",
    "assemble",
    "chunk_frame",
    "chunk_name",
    "done_patients",
    "missing_ranges",
    "parquet_writer",
    "prepare_dir",
    "read_chunks",
    "read_cohort",
    "spec_toml",
    "write_atomic",
]

MANIFEST = "manifest.json"
"""The file of a cohort directory that holds the spec as parsed."""
MAX_MANIFEST_BYTES = 16 * 2**20
"""The largest manifest read (a spec file is at most 1 MB)."""
_FORMAT = "rehab-dashboard cohort"
_CHUNK = re.compile(r"p(\d{8})-(\d{8})\.parquet")


def chunk_frame(spec: CohortSpec, first: int, stop: int) -> pd.DataFrame:
    """The rows of patients ``first`` … ``stop`` − 1 of the cohort ``spec`` as a typed DataFrame
    (one task's result)."""
    cols = run_patients(spec, range(first, stop))
    frame = pd.DataFrame(cols)
    types: dict[str, str] = {"patient": "int64", "k": "int64", "diverged": "bool"}
    types.update(metric_columns())
    return frame.astype(types)


def chunk_name(first: int, stop: int) -> str:
    """The chunk file of patients ``first`` … ``stop`` − 1: ``p<first>-<last>.parquet``."""
    return f"p{first:08d}-{stop - 1:08d}.parquet"


def done_patients(out: str | Path) -> list[tuple[int, int]]:
    """The ``(first, stop)`` patient ranges held by the chunk files of the cohort directory
    ``out``."""
    chunks = Path(out) / "chunks"
    ranges = []
    if chunks.is_dir():
        for p in chunks.iterdir():
            m = _CHUNK.fullmatch(p.name)
            if m:
                ranges.append((int(m.group(1)), int(m.group(2)) + 1))
    return sorted(ranges)


def missing_ranges(total: int, done: Sequence[tuple[int, int]], size: int) -> list[tuple[int, int]]:
    """The patients 0 … ``total`` − 1 not in ``done``, cut into chunks of at most ``size``
    consecutive ones."""
    covered = [False] * total
    for first, stop in done:
        for i in range(first, min(stop, total)):
            covered[i] = True
    out: list[tuple[int, int]] = []
    i = 0
    while i < total:
        if covered[i]:
            i += 1
            continue
        j = i
        while j < total and not covered[j] and j - i < size:
            j += 1
        out.append((i, j))
        i = j
    return out


def parquet_writer(frame: pd.DataFrame) -> Callable[[IO[bytes]], None]:
    """A function writing ``frame`` as Parquet to the binary file it is given."""

    def write(fh: IO[bytes]) -> None:
        frame.to_parquet(fh, index=False)

    return write


def write_atomic(path: Path, write: Callable[[IO[bytes]], Any]) -> None:
    """``write`` the file ``path`` of the directory so that it is whole or absent, and nothing
    temporary stays behind if the process is killed
    (:func:`~rehab_dashboard.library.files.write_atomic`)."""
    files.write_atomic(path, write, "--out")


def _manifest(spec: CohortSpec) -> dict[str, Any]:
    return {"format": _FORMAT, "version": 1, "patients": spec.patients, "spec": spec.to_dict()}


def _read_manifest(path: Path) -> Any:
    data = files.read_regular(path, MAX_MANIFEST_BYTES, "--out: the manifest")
    try:
        return json.loads(data.decode("utf-8"))
    except ValueError as exc:
        raise ConfigError(f"--out: {echo(str(path))} is not valid JSON: {exc}") from None


def _is_ours(found: Any) -> bool:
    return isinstance(found, dict) and found.get("format") == _FORMAT and "spec" in found


def prepare_dir(out: Path, spec: CohortSpec, text: str | None, *, resume: bool) -> None:
    """Make ``out`` a cohort directory for ``spec`` (manifest, spec.toml, chunks/), or check that
    it is one when resuming; ConfigError says why not, before anything is written. ``text`` is
    the spec file's text, copied as spec.toml (None: the spec written out).

    Written only into a new or empty folder, or, with ``resume``, into a folder this command
    made (its manifest, naming the same spec); a folder holding anything else is refused,
    never overwritten.
    """
    out = files.check_out_dir(out, "--out")
    manifest = out / MANIFEST
    wanted = json.loads(json.dumps(_manifest(spec)))
    entries = _entries(out)
    if MANIFEST in entries:
        found = _read_manifest(manifest)
        if not _is_ours(found):
            raise ConfigError(
                f"--out: {echo(str(out))} holds a {MANIFEST} that is not a cohort's; allowed: a "
                "new or empty folder, or one a cohort run made"
            )
        if not resume:
            raise ConfigError(
                f"--out: {echo(str(out))} already holds a cohort; add --resume to continue it, "
                "or choose another directory"
            )
        if found != wanted:
            raise ConfigError(
                f"--resume: the spec differs from the one {echo(str(out))} was started with; run "
                "it into another directory"
            )
        _drop_stale(out)
    elif entries:
        raise ConfigError(
            f"--out: {echo(str(out))} is not empty and holds no cohort ({len(entries)} entries, "
            f"e.g. {echo(sorted(entries)[0])}); allowed: a new or empty folder"
            + (", or one a cohort run made (--resume)" if resume else "")
        )
    try:
        (out / "chunks").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out: {echo(str(out))}: cannot create it: {exc.strerror}") from None
    if not manifest.exists():
        body = json.dumps(wanted, indent=1).encode()
        write_atomic(manifest, lambda fh: fh.write(body))
    copy = out / "spec.toml"
    if not copy.exists():
        spec_text = (text if text is not None else spec_toml(spec)).encode()
        write_atomic(copy, lambda fh: fh.write(spec_text))


def _entries(out: Path) -> list[str]:
    try:
        return [p.name for p in out.iterdir()]
    except FileNotFoundError:
        return []
    except OSError as exc:
        raise ConfigError(f"--out: {echo(str(out))}: cannot be read: {exc.strerror}") from None


_STALE = re.compile(r"\..+\.tmp")


def _drop_stale(out: Path) -> None:
    """Remove the temporary files a run killed on a system without unnamed files left in a
    cohort directory (this command's own folder: its manifest was checked)."""
    for folder in (out, out / "chunks"):
        with contextlib.suppress(OSError):
            for p in folder.iterdir():
                if _STALE.fullmatch(p.name) and p.is_file():
                    p.unlink(missing_ok=True)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return json.dumps(str(v), ensure_ascii=False)


def spec_toml(spec: CohortSpec) -> str:
    """A spec file that parses back to ``spec`` (for specs given as objects, not files)."""
    lines = [f"name = {_toml_value(spec.name)}", f"n = {spec.n}", f"seed = {spec.seed}",
             f"controllers = {_toml_value(spec.controllers)}",
             f"converged_ratio = {spec.converged_ratio!r}", "", "[set]"]  # fmt: skip
    for key, value in spec.base.to_flat().items():
        if value is not None:
            lines.append(f'"{key}" = {_toml_value(value)}')
    lines += ["", "[vary]"]
    for v in spec.vary:
        if v.kind in ("choice", "grid"):
            rule = f"{v.kind} = {_toml_value(v.values)}"
        elif v.kind == "uniform":
            rule = f'dist = "uniform", low = {v.low!r}, high = {v.high!r}'
        else:
            rule = (f'dist = "normal", mean = {v.mean!r}, std = {v.std!r}, low = {v.low!r}, '
                    f"high = {v.high!r}")  # fmt: skip
        lines.append(f'"{v.key}" = {{ {rule} }}')
    return "\n".join(lines) + "\n"


def assemble(frames: Sequence[pd.DataFrame], spec: CohortSpec) -> pd.DataFrame:
    """The rows of the chunks ``frames`` in patient order; refuses a table with a patient of
    ``spec`` missing or twice."""
    table = pd.concat(frames, ignore_index=True) if frames else chunk_frame(spec, 0, 0)
    table = table.sort_values("patient", kind="stable").reset_index(drop=True)
    patients = table["patient"].drop_duplicates().tolist()
    if patients != list(range(spec.patients)):
        raise ConfigError(f"cohort: {len(patients)} of {spec.patients} patients in the table")
    if table.duplicated(["patient", "controller", "k"]).any():
        raise ConfigError("cohort: a patient's rows are in the table twice")
    return table


def read_chunks(out: str | Path, spec: CohortSpec) -> pd.DataFrame:
    """The rows of every chunk file of the cohort directory ``out``, in patient order, checked
    complete against ``spec``."""
    base = Path(out) / "chunks"
    frames = [_read_parquet(base / chunk_name(a, b)) for a, b in done_patients(out)]
    return assemble(frames, spec)


def _read_parquet(path: Path) -> pd.DataFrame:
    with files.open_regular(path, "cohort") as fh:
        return pd.read_parquet(fh)


def read_cohort(out: str | Path) -> tuple[CohortSpec, pd.DataFrame]:
    """The finished cohort directory ``out``: its spec (from the manifest) and its table."""
    d = files.check_path(out, "cohort", ConfigError)
    if not (d / MANIFEST).exists():
        raise ConfigError(f"cohort: {echo(str(d))} holds no cohort (no {MANIFEST})")
    manifest = _read_manifest(d / MANIFEST)
    if not _is_ours(manifest):
        raise ConfigError(f"cohort: {str(d / MANIFEST)!r} is not a cohort manifest")
    spec = CohortSpec.from_dict(manifest["spec"])
    table_path = d / "cohort.parquet"
    if not table_path.exists():
        raise ConfigError(f"cohort: {str(d)!r} is not finished (no cohort.parquet); --resume it")
    return spec, _read_parquet(table_path)
