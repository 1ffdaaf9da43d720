"""Every file door of the command line: writers write only to a regular file or a new path (a
device node, a FIFO, a folder is refused before anything is written, and stays what it was),
readers read only regular files within a limit, and bad values are one-line refusals (exit 2).

A character device is made with ``mknod`` in the test's folder (a copy of ``/dev/null``'s device
number) so a writer that replaced it would replace that copy, never the system's ``/dev/null``.
"""

from __future__ import annotations

import os
import stat
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from rehab_dashboard.cli.main import main
from rehab_dashboard.core.config import Config, ConfigError
from rehab_dashboard.library.files import read_regular, write_atomic, write_text_atomic
from rehab_dashboard.library.fis import fis_text

FAST = ("--set", "session.iterations=1")
HUGE = "9" * 5000


def run(capsys: pytest.CaptureFixture[str], *args: str, timeout: float = 60.0) -> tuple[int, str]:
    """``main(args)`` on a thread: a reader that blocks (a FIFO) fails the test, not the run."""
    box: dict[str, Any] = {}

    def go() -> None:
        try:
            box["code"] = main(list(args))
        except SystemExit as exc:
            box["code"] = exc.code

    thread = threading.Thread(target=go, daemon=True)
    thread.start()
    thread.join(timeout)
    assert not thread.is_alive(), f"{args} did not return within {timeout} s (blocked)"
    _, err = capsys.readouterr()
    return int(box["code"]), err


def refused(capsys: pytest.CaptureFixture[str], *args: str) -> str:
    code, err = run(capsys, *args)
    lines = err.strip().splitlines()
    assert code == 2, (args, err[-2000:])
    assert len(lines) == 1 and "Traceback" not in err, err[-2000:]
    assert "allowed" in lines[0], lines[0]
    return lines[0]


def fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


def device(path: Path) -> Path:
    """A character device with /dev/null's number, made here (root only)."""
    if os.geteuid() != 0:
        pytest.skip("mknod of a character device needs root")
    os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(1, 3))
    return path


def kind(path: Path) -> str:
    mode = os.lstat(path).st_mode
    return "fifo" if stat.S_ISFIFO(mode) else "char" if stat.S_ISCHR(mode) else "other"


def session_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> Path:
    path = tmp_path / "s.json"
    assert run(capsys, "save", "--out", str(path), *FAST)[0] == 0
    return path


# -- writers ----------------------------------------------------------------------------------


WRITERS: list[tuple[str, Callable[[Path, Path], list[str]]]] = [
    ("save --out", lambda t, lib: ["save", "--out", str(t), *FAST]),
    ("import --out", lambda t, lib: ["import", "examples/clinic-sample.csv", "--no-save",
                                     "--out", str(t)]),
    ("import --report", lambda t, lib: ["import", "examples/clinic-sample.csv", "--no-save",
                                        "--report", str(t)]),
    ("sessions load --out", lambda t, lib: ["sessions", "load", "one", "--store", str(lib),
                                            "--out", str(t)]),
    ("report --out", lambda t, lib: ["report", "--out", str(t), *FAST]),
    ("compare --out", lambda t, lib: ["compare", "one", "one", "--store", str(lib),
                                      "--out", str(t)]),
    ("fuzzy --export-fis", lambda t, lib: ["fuzzy", "--export-fis", str(t)]),
]  # fmt: skip


@pytest.fixture
def library(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> Path:
    lib = tmp_path / "lib.sqlite3"
    assert run(capsys, "sessions", "save", "one", "--store", str(lib), *FAST)[0] == 0
    return lib


@pytest.mark.parametrize("special", ["fifo", "char", "dir"])
@pytest.mark.parametrize(("what", "args"), WRITERS, ids=[w for w, _ in WRITERS])
def test_a_writer_refuses_what_is_not_a_regular_file_and_leaves_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], library: Path, what: str, args: Any,
    special: str,
) -> None:  # fmt: skip
    target = tmp_path / "target"
    if special == "fifo":
        fifo(target)
        expected = "is a FIFO (named pipe)"
    elif special == "char":
        device(target)
        expected = "is a character device"
    else:
        target.mkdir()
        expected = "is a directory"
    line = refused(capsys, *args(target, library))
    assert f"'{target}': {expected}; allowed: a regular file or a new path" in line, line
    if special == "dir":
        assert target.is_dir() and not any(target.iterdir())
    else:
        assert kind(target) == special, f"{what} replaced the {special}"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["lib.sqlite3", "target"])


def test_writers_into_a_folder_refuse_a_special_file_inside_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], library: Path
) -> None:
    out = tmp_path / "csv"
    out.mkdir()
    fifo(out / "metrics_ilic.csv")
    for args in (
        ["simulate", "--csv", str(out), *FAST],
        ["sessions", "load", "one", "--store", str(library), "--csv", str(out)],
    ):
        line = refused(capsys, *args)
        assert "metrics_ilic.csv': is a FIFO (named pipe)" in line, line
        assert kind(out / "metrics_ilic.csv") == "fifo"
    not_a_folder = tmp_path / "file.txt"
    not_a_folder.write_text("mine", encoding="utf-8")
    for args in (
        ["simulate", "--csv", str(not_a_folder), *FAST],
        ["reproduce", "--out", str(not_a_folder)],
    ):
        line = refused(capsys, *args)
        assert "is a regular file; allowed: a folder" in line, line
    assert not_a_folder.read_text(encoding="utf-8") == "mine"


def test_a_regular_target_is_replaced_whole_through_a_link_keeping_its_mode(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    real = tmp_path / "real.json"
    real.write_text("old", encoding="utf-8")
    real.chmod(0o640)
    link = tmp_path / "link.json"
    link.symlink_to(real)
    assert run(capsys, "save", "--out", str(link), *FAST)[0] == 0
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert real.read_text(encoding="utf-8").startswith("{")
    assert stat.S_IMODE(real.stat().st_mode) == 0o640
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.json", "real.json"]


def test_a_failed_write_leaves_the_old_file_and_nothing_temporary(tmp_path: Path) -> None:
    path = tmp_path / "keep.txt"
    path.write_text("before", encoding="utf-8")

    def half(fh: Any) -> None:
        fh.write(b"half of it")
        raise OSError(28, "No space left on device")

    with pytest.raises(ConfigError, match="cannot write: No space left on device"):
        write_atomic(path, half, "--out")
    assert path.read_text(encoding="utf-8") == "before"
    assert [p.name for p in tmp_path.iterdir()] == ["keep.txt"]
    write_text_atomic(path, "after", "--out")
    assert path.read_text(encoding="utf-8") == "after"
    assert [p.name for p in tmp_path.iterdir()] == ["keep.txt"]


@pytest.mark.parametrize("special", ["fifo", "char", "dir"])
def test_a_library_file_must_be_a_regular_file_or_a_new_path(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], special: str
) -> None:
    store = tmp_path / "lib"
    if special == "fifo":
        fifo(store)
    elif special == "char":
        device(store)
    else:
        store.mkdir()
    for args in (["sessions", "list"], ["sessions", "save", "x", *FAST]):
        line = refused(capsys, *args, "--store", str(store))
        assert line.startswith(f"rehab-dashboard: error: --store '{store}': is a"), line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lib"]  # no lib-journal, no lib-wal


# -- readers ----------------------------------------------------------------------------------


def _fis(tmp_path: Path, text: str) -> str:
    path = tmp_path / "r.fis"
    path.write_text(text, encoding="utf-8")
    return str(path)


def test_readers_refuse_special_files_at_once(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    pipe = str(fifo(tmp_path / "pipe"))
    spec = tmp_path / "out"
    cases = [
        (["simulate", "--set", f"robot.urdf={pipe}"], "robot.urdf: file"),
        (["simulate", "--set", f"fuzzy.fis={pipe}"], "fuzzy.fis: file"),
        (["fuzzy", "--fis", pipe], "fuzzy.fis: file"),
        (["simulate", "--config", pipe], "config file"),
        (["import", pipe, "--no-save"], "CSV log"),
        (["sessions", "save", "--from", pipe, "--store", str(tmp_path / "l.sqlite3")],
         "session file"),
        (["cohort", pipe, "--out", str(spec)], "spec: file"),
    ]  # fmt: skip
    for args, what in cases:
        line = refused(capsys, *args)
        assert f"{what} '{pipe}': is a FIFO (named pipe); allowed: a regular file" in line, line
    for dev in ("/dev/zero", "/dev/urandom"):
        for args, what in (
            (["simulate", "--set", f"robot.urdf={dev}"], "robot.urdf: file"),
            (["simulate", "--set", f"fuzzy.fis={dev}"], "fuzzy.fis: file"),
            (["import", dev, "--no-save"], "CSV log"),
        ):
            line = refused(capsys, *args)
            assert f"{what} '{dev}': is a character device; allowed: a regular file" in line


def test_a_large_urdf_is_refused_before_it_is_parsed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    urdf = tmp_path / "big.urdf"
    text = Path("assets/robot/arm.urdf").read_text(encoding="utf-8")
    urdf.write_text(text.replace("<robot", "<!--" + "x" * 2**20 + "-->\n<robot", 1), "utf-8")
    line = refused(capsys, "simulate", "--set", f"robot.urdf={urdf}")
    assert "larger than the limit; allowed: at most 1 MB" in line, line


@pytest.mark.parametrize("axis", ["0 -1", "0 -1 0 1", "", "nan 0 0"])
def test_a_urdf_axis_without_three_numbers_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], axis: str
) -> None:
    text = Path("assets/robot/arm.urdf").read_text(encoding="utf-8")
    urdf = tmp_path / "a.urdf"
    urdf.write_text(text.replace('<axis xyz="0 -1 0"/>', f'<axis xyz="{axis}"/>', 1), "utf-8")
    line = refused(capsys, "simulate", "--set", f"robot.urdf={urdf}")
    assert line.startswith(f"rehab-dashboard: error: robot.urdf: {urdf}: "), line


def test_read_regular_reads_at_most_the_limit(tmp_path: Path) -> None:
    path = tmp_path / "f"
    path.write_bytes(b"a" * 100)
    assert read_regular(path, 100, "x") == b"a" * 100
    assert read_regular(path, 10, "x", allow_more=True) == b"a" * 11
    with pytest.raises(ConfigError, match="larger than the limit; allowed: at most 10 bytes"):
        read_regular(path, 10, "x")


# -- values that used to be internal errors ------------------------------------------------------

LIST_KEYS = sorted(k for k, v in Config().to_flat().items() if isinstance(v, list | tuple))
PATH_KEYS = ["robot.urdf", "fuzzy.fis"]


@pytest.mark.parametrize("key", LIST_KEYS)
def test_a_5000_digit_number_in_any_list_key_is_refused_naming_the_key(
    capsys: pytest.CaptureFixture[str], key: str
) -> None:
    n = len(Config().get(key))
    items = ", ".join([HUGE, *["1"] * (n - 1)])
    line = refused(capsys, "simulate", "--set", f"{key}=[{items}]", *FAST)
    assert line.startswith(f"rehab-dashboard: error: {key}"), line
    assert "5000" in line or key == "fuzzy.rules", line


@pytest.mark.parametrize("key", PATH_KEYS)
def test_a_nul_byte_in_a_path_key_is_refused(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, key: str
) -> None:
    line = refused(capsys, "simulate", "--set", f"{key}=a\x00b", *FAST)
    assert f"{key}: 'a\\x00b' holds a NUL byte" in line, line
    group, name = key.split(".")
    config = tmp_path / "c.json"
    config.write_text(f'{{"{group}": {{"{name}": "a\\u0000b"}}}}', encoding="utf-8")
    line = refused(capsys, "simulate", "--config", str(config), *FAST)
    assert f"{key}: 'a\\x00b' holds a NUL byte" in line, line


PATH_OPTIONS = [
    ["save", "--out", "a\x00b", *FAST],
    ["simulate", "--config", "a\x00b"],
    ["simulate", "--csv", "a\x00b", *FAST],
    ["import", "a\x00b", "--no-save"],
    ["sessions", "list", "--store", "a\x00b"],
    ["sessions", "show", "a\x00b"],
    ["fuzzy", "--fis", "a\x00b"],
    ["fuzzy", "--export-fis", "a\x00b"],
    ["report", "--out", "a\x00b", *FAST],
    ["reproduce", "--out", "a\x00b"],
    ["cohort", "a\x00b", "--out", "x"],
    ["cohort", "examples/cohort.toml", "--out", "a\x00b"],
]


@pytest.mark.parametrize("args", PATH_OPTIONS, ids=[" ".join(a[:2]) for a in PATH_OPTIONS])
def test_a_nul_byte_in_any_path_option_is_refused(
    capsys: pytest.CaptureFixture[str], args: list[str]
) -> None:
    assert "holds a NUL byte" in refused(capsys, *args)


FIS_PLACES = [
    ("[0.21233045007200477 -1]", f"[{HUGE} -1]"),
    ("[0.21233045007200477 -1]", f"[0.2 {HUGE}]"),
    ("Range=[-1 1]", f"Range=[-1 {HUGE}]"),
    ("NumMFs=5", f"NumMFs={HUGE}"),
    ("NumRules=25", f"NumRules={HUGE}"),
    ("1 1, 1 (1) : 1", f"{HUGE} 1, 1 (1) : 1"),
    ("1 1, 1 (1) : 1", f"1 1, 1 ({HUGE}) : 1"),
    ("1 1, 1 (1) : 1", f"1 1, 1 (1) : {HUGE}"),
]


@pytest.mark.parametrize(("old", "new"), FIS_PLACES, ids=[str(i) for i in range(len(FIS_PLACES))])
def test_a_fis_with_a_5000_digit_number_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], old: str, new: str
) -> None:
    text = fis_text(Config().fuzzy)
    assert old in text
    line = refused(capsys, "fuzzy", "--fis", _fis(tmp_path, text.replace(old, new, 1)))
    assert "fuzzy" in line, line


def test_an_id_too_long_for_the_library_is_refused(
    capsys: pytest.CaptureFixture[str], library: Path
) -> None:
    for ref in ("12345678901234567890123", "9223372036854775808", HUGE):
        line = refused(capsys, "sessions", "show", ref, "--store", str(library))
        assert "is out of range; allowed: ids 1 to 9223372036854775807" in line, line
    code, err = run(capsys, "sessions", "show", "²", "--store", str(library))  # a digit, not 0-9
    assert code == 2 and "no saved session named '²'" in err, err


def test_unknown_keys_are_echoed_with_control_characters_escaped(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    title = "x\x1b]0;pwned\x07\u202e"
    line = refused(capsys, "simulate", "--set", f"{title}=1")
    assert "\x1b" not in line and "\x07" not in line and "\u202e" not in line
    assert "x\\x1b]0;pwned\\x07\\u202e: unknown key" in line, line
    config = tmp_path / "c.toml"
    config.write_text(f'[controller]\n"{title}" = 1\n', encoding="utf-8")
    line = refused(capsys, "simulate", "--config", str(config))
    assert "\x1b" not in line and "\\x1b" in line, line
