"""Reading a CSV log: header, units, rows and repetitions checked, converted to SI units.

The format is described in :mod:`rehab_dashboard.library.importer`. Refusals
(:class:`~rehab_dashboard.library.csv_format.CSVImportError`) name the line (1 is the header) and
the column.
"""

from __future__ import annotations

import csv
import hashlib
import io as _stdio
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rehab_dashboard.core.config.fields import echo
from rehab_dashboard.core.words import numbered
from rehab_dashboard.library.csv_format import (
    COLUMN_KIND,
    MIN_SAMPLES,
    PAIRS,
    RATE_TOLERANCE,
    REQUIRED,
    CSVImportError,
    ImportOptions,
    canonical_name,
    normal_unit,
    split_header,
    unit_factor,
)
from rehab_dashboard.library.files import check_path, open_regular
from rehab_dashboard.library.recording import RecordedRepetition, Recording

__all__ = ["parse_recording", "read_recording"]


def read_recording(path: str | Path, options: ImportOptions | None = None) -> Recording:
    """Read and check the CSV log at ``path`` (see the module's docstring for its format), with
    the ``options`` of :func:`parse_recording`."""
    opts = options or ImportOptions()
    p = check_path(path, "CSV log", CSVImportError)
    with open_regular(p, "CSV log", CSVImportError) as fh:
        _check_size(os.fstat(fh.fileno()).st_size, opts, str(p))
        try:
            data = fh.read(opts.max_bytes + 1)
        except OSError as exc:
            raise CSVImportError(f"{p}: cannot read: {exc.strerror}") from None
    return parse_recording(data, source=p.name, options=opts)


def _check_size(size: int, opts: ImportOptions, source: str) -> None:
    if size > opts.max_bytes:
        raise CSVImportError(
            f"{source}: the file is {size / 2**20:.1f} MB; the limit is "
            f"{opts.max_bytes / 2**20:g} MB (--max-mb); allowed: at most that"
        )


def parse_recording(
    data: bytes, *, source: str = "CSV", options: ImportOptions | None = None
) -> Recording:
    """Check and convert the bytes ``data`` of a CSV log, named ``source`` in messages, to a
    :class:`Recording` in SI units, read with ``options`` (None: the defaults)."""
    opts = options or ImportOptions()
    _check_size(len(data), opts, source)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise CSVImportError(
            f"{source}: not UTF-8 text (byte {exc.start}); allowed: UTF-8 text"
        ) from None
    reader = _Reader(csv.reader(_stdio.StringIO(text, newline="")), source)
    header, header_line = _read_header(reader, source)
    columns, units, factors = _columns(header, header_line, opts, source)
    values, lines = _read_rows(reader, header, columns, source)
    t_all = values[:, columns["t"]] * factors["t"]
    blocks = _blocks(values, lines, columns, t_all, opts, source)
    _check_time(t_all, lines, blocks, source)
    reps = []
    for k, start, stop in blocks:
        reps.append(_repetition(k, start, stop, values, lines, columns, factors, t_all))
    return Recording(
        source=source,
        source_sha256=hashlib.sha256(data).hexdigest(),
        units=units,
        qdot_recorded="qdot1" in columns,
        repetitions=tuple(reps),
    )


class _Reader:
    """A ``csv.reader`` whose errors (a cell over the module's 131,072-character limit, a NUL)
    are refusals naming the line."""

    def __init__(self, reader: Any, source: str) -> None:
        self._reader = reader
        self._source = source

    @property
    def line_num(self) -> int:
        return int(self._reader.line_num)

    def __iter__(self) -> _Reader:
        return self

    def __next__(self) -> list[str]:
        try:
            return next(self._reader)
        except csv.Error as exc:
            raise CSVImportError(
                f"{self._source}: line {self._reader.line_num}: {exc}; allowed: cells of at "
                f"most {csv.field_size_limit()} characters, no NUL byte"
            ) from None


def _read_header(reader: Any, source: str) -> tuple[list[str], int]:
    for row in reader:
        if not row or all(not c.strip() for c in row) or row[0].lstrip().startswith("#"):
            continue
        return row, reader.line_num
    raise CSVImportError(f"{source}: the file is empty (no header row)")


def _columns(
    header: Sequence[str], line: int, opts: ImportOptions, source: str
) -> tuple[dict[str, int], dict[str, str], dict[str, float]]:
    columns: dict[str, int] = {}
    units: dict[str, str] = {}
    factors: dict[str, float] = {}
    for i, cell in enumerate(header):
        parts = split_header(cell)
        raw_name = parts[0] if parts else cell
        name = canonical_name(raw_name)
        if name is None:
            continue
        if name in columns:
            raise CSVImportError(
                f"{source}: line {line}: columns {columns[name] + 1} and {i + 1} both give {name}"
            )
        columns[name] = i
        if name == "repetition":
            continue
        kind = COLUMN_KIND[name]
        unit = parts[1] if parts and parts[1] else opts.default_unit(kind)
        where = f"{source}: line {line}, column {i + 1} ({echo(cell.strip())})"
        factors[name] = unit_factor(kind, unit, where)
        units[name] = normal_unit(unit)
    missing = [c for c in REQUIRED if c not in columns]
    if missing:
        found = ", ".join(c.strip() for c in header if c.strip()) or "nothing"
        raise CSVImportError(
            f"{source}: line {line}: missing column{'s' if len(missing) > 1 else ''} "
            f"{', '.join(missing)}; the header has {found}"
        )
    for a, b in PAIRS:
        if (a in columns) != (b in columns):
            have, lack = (a, b) if a in columns else (b, a)
            raise CSVImportError(
                f"{source}: line {line}: column {lack} is missing "
                f"({have} is given: give both or neither)"
            )
    return columns, units, factors


def _read_rows(
    reader: Any, header: Sequence[str], columns: dict[str, int], source: str
) -> tuple[np.ndarray, np.ndarray]:
    wanted = sorted(columns.items(), key=lambda kv: kv[1])
    rows: list[list[float]] = []
    lines: list[int] = []
    width = len(header)
    for row in reader:
        line = reader.line_num
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != width:
            raise CSVImportError(
                f"{source}: line {line}: {numbered(len(row), 'cell')}, the header has {width}; "
                f"allowed: {numbered(width, 'cell')}"
            )
        out = []
        for name, i in wanted:
            out.append(_number(row[i], line, name, header[i], source))
        rows.append(out)
        lines.append(line)
    if not rows:
        raise CSVImportError(f"{source}: no data rows after the header")
    values = np.empty((len(rows), max(columns.values()) + 1))
    values[:] = np.nan
    arr = np.asarray(rows, dtype=float)
    for j, (_, i) in enumerate(wanted):
        values[:, i] = arr[:, j]
    return values, np.asarray(lines)


def _number(cell: str, line: int, name: str, head: str, source: str) -> float:
    s = cell.strip()
    where = f"{source}: line {line}, column {echo(head.strip())}"
    if not s:
        raise CSVImportError(f"{where}: empty cell; allowed: a finite number")
    try:
        v = float(s)
    except ValueError:
        raise CSVImportError(
            f"{where}: {echo(s)} is not a number; allowed: a finite number"
        ) from None
    if not math.isfinite(v):
        raise CSVImportError(f"{where}: {echo(s)} is not a finite number; allowed: a finite number")
    if name == "repetition" and not v.is_integer():
        raise CSVImportError(
            f"{where}: repetition {echo(s)} is not an integer; allowed: a whole number"
        )
    return v


def _blocks(
    values: np.ndarray,
    lines: np.ndarray,
    columns: dict[str, int],
    t: np.ndarray,
    opts: ImportOptions,
    source: str,
) -> list[tuple[int, int, int]]:
    """``[(k, first index, end index), ...]`` of the repetitions in file order."""
    n = values.shape[0]
    if "repetition" in columns:
        rep = values[:, columns["repetition"]].astype(np.int64)
        if rep[0] < 0:
            raise CSVImportError(
                f"{source}: line {lines[0]}, column repetition: repetition {rep[0]} is negative"
            )
    elif opts.period is not None:
        rep = 1 + np.floor((t - t[0]) / opts.period + 1e-9).astype(np.int64)
    else:
        rep = np.ones(n, dtype=np.int64)
    cuts = np.flatnonzero(np.diff(rep) != 0) + 1
    starts = np.concatenate([[0], cuts])
    stops = np.concatenate([cuts, [n]])
    blocks: list[tuple[int, int, int]] = []
    for start, stop in zip(starts, stops, strict=True):
        k = int(rep[start])
        if blocks:
            prev = blocks[-1][0]
            if k < prev or k == prev:
                raise CSVImportError(
                    f"{source}: line {lines[start]}, column repetition: {k} after {prev}; "
                    "the rows of a repetition must be consecutive, in increasing order"
                )
            if k > prev + 1:
                gap = f"{prev + 1}" if k == prev + 2 else f"{prev + 1}–{k - 1}"
                raise CSVImportError(
                    f"{source}: line {lines[start]}, column repetition: repetition {gap} is "
                    f"empty (the column goes from {prev} to {k})"
                )
        count = int(stop - start)
        if count < MIN_SAMPLES:
            raise CSVImportError(
                f"{source}: lines {lines[start]}–{lines[stop - 1]}, column repetition: "
                f"repetition {k} has {count} sample{'s' if count != 1 else ''}; "
                f"at least {MIN_SAMPLES} are needed"
            )
        blocks.append((k, int(start), int(stop)))
    return blocks


def _check_time(
    t: np.ndarray, lines: np.ndarray, blocks: list[tuple[int, int, int]], source: str
) -> None:
    steps = []
    for _, start, stop in blocks:
        dt = np.diff(t[start:stop])
        bad = np.flatnonzero(dt <= 0)
        if bad.size:
            i = start + int(bad[0]) + 1
            raise CSVImportError(
                f"{source}: line {lines[i]}, column t: time {t[i]:.6g} s does not increase "
                f"(line {lines[i - 1]} has {t[i - 1]:.6g} s)"
            )
        steps.append(dt)
    all_steps = np.concatenate(steps)
    ref = float(np.median(steps[0]))
    off = np.abs(all_steps - ref) > RATE_TOLERANCE * ref
    if np.any(off):
        j = int(np.flatnonzero(off)[0])
        # locate the sample: walk the blocks
        for _, start, stop in blocks:
            m = stop - start - 1
            if j < m:
                i = start + j + 1
                break
            j -= m
        raise CSVImportError(
            f"{source}: line {lines[i]}, column t: sampling step {t[i] - t[i - 1]:.6g} s differs "
            f"from the first repetition's {ref:.6g} s by more than {RATE_TOLERANCE:.0%} "
            "(mixed sampling rates)"
        )


def _repetition(
    k: int,
    start: int,
    stop: int,
    values: np.ndarray,
    lines: np.ndarray,
    columns: dict[str, int],
    factors: dict[str, float],
    t_all: np.ndarray,
) -> RecordedRepetition:
    def col(name: str) -> np.ndarray:
        a = values[start:stop, columns[name]]
        f = factors[name]
        return a * f if f != 1.0 else a.copy()

    t_abs = t_all[start:stop]
    t = t_abs - t_abs[0]
    q = np.stack([col("q1"), col("q2")], axis=1)
    if "qdot1" in columns:
        qdot = np.stack([col("qdot1"), col("qdot2")], axis=1)
    else:
        qdot = np.gradient(q, t, axis=0)
    fkd = np.stack([col("Fkd1"), col("Fkd2")], axis=1) if "Fkd1" in columns else None
    return RecordedRepetition(
        k=k,
        t=t,
        q=q,
        qdot=qdot,
        F=np.stack([col("F1"), col("F2")], axis=1),
        Fkd=fkd,
        first_row=int(lines[start]),
    )
