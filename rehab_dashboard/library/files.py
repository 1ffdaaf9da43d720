"""The user's files in and out, by one rule: a regular file (or, to write, a new path), never more
than a stated limit, and no write that destroys what it did not make.

* **Reading** (:func:`read_regular`, :func:`open_regular`): the file is opened without waiting
  (a FIFO does not block for a writer) and refused unless it is a regular file: ``/dev/zero``,
  ``/dev/urandom``, a FIFO, a socket or a directory is refused in one line, and at most ``limit``
  bytes are read.
* **Writing** (:func:`check_target`, :func:`write_atomic`): the target must be a regular file or
  a path that does not exist yet, in a folder that does; a device node, a FIFO, a directory is
  refused before anything is written (``save --out /dev/null`` does not replace the system's
  ``/dev/null``). The new content goes to a file without a name in the target's folder
  (``O_TMPFILE``) that gets the target's name only once it is whole, so a process killed
  meanwhile leaves nothing behind; where the system has no such files, a hidden temporary file
  beside the target is renamed over it. A target that is a symbolic link to a regular file is
  written through the link (the link stays); an existing file keeps its permissions.
* **Folders** (:func:`check_out_dir`): an output folder must be a folder or a new path whose
  parent is a folder.
* A path holding a NUL byte (which no system call accepts) is refused naming the option.

``what`` names the option or key in every message (``--out``, ``robot.urdf``).
"""

from __future__ import annotations

import contextlib
import csv
import ctypes
import errno
import io
import os
import secrets
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.core.config.fields import echo, echo_path
from rehab_dashboard.core.libc import c_library

__all__ = [
    "check_out_dir",
    "check_path",
    "check_target",
    "kind_of",
    "open_regular",
    "read_regular",
    "write_atomic",
    "write_csv_atomic",
    "write_text_atomic",
]


def check_path(path: str | os.PathLike[str], what: str, error: type[Exception]) -> Path:
    """``path`` as a :class:`~pathlib.Path`; refuses an empty path and one with a NUL byte (an
    ``error`` naming ``what``)."""
    text = os.fspath(path)
    if "\x00" in text:
        raise error(f"{what}: {echo(text)} holds a NUL byte; allowed: a path without NUL bytes")
    if not text.strip():
        raise error(f"{what}: the path is empty; allowed: a file's path")
    return Path(text).expanduser()


def _q(path: str | os.PathLike[str]) -> str:
    """A path as a message shows it: quoted, control characters escaped, cut in the middle."""
    return echo_path(os.fspath(path))


def kind_of(mode: int) -> str:
    """What a file of the ``st_mode`` ``mode`` is, for a refusal ("a FIFO", "a character
    device")."""
    for test, name in (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISSOCK, "a socket"),
        (stat.S_ISREG, "a regular file"),
    ):
        if test(mode):
            return name
    return "a special file"


def _size(n: int) -> str:
    if n >= 2**20:
        return f"{n / 2**20:g} MB"
    return f"{n / 1024:g} KB" if n >= 1024 else f"{n} bytes"


def open_regular(
    path: str | os.PathLike[str], what: str, error: type[Exception] = ConfigError
) -> IO[bytes]:
    """``path`` opened for reading, refused unless it is a regular file (see the module; an
    ``error`` naming ``what``)."""
    p = check_path(path, what, error)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0)
    try:
        fd = os.open(p, flags | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise error(f"{what} {_q(p)}: cannot read: {exc.strerror}") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise error(f"{what} {_q(p)}: is {kind_of(mode)}; allowed: a regular file")
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_regular(
    path: str | os.PathLike[str],
    limit: int,
    what: str,
    error: type[Exception] = ConfigError,
    *,
    allow_more: bool = False,
) -> bytes:
    """At most ``limit`` bytes of the regular file ``path``; a larger file is refused (an
    ``error`` naming ``what``).

    With ``allow_more`` the first ``limit + 1`` bytes are returned instead (the caller decides).
    """
    with open_regular(path, what, error) as fh:
        try:
            data = fh.read(limit + 1)
        except OSError as exc:
            raise error(f"{what} {_q(path)}: cannot read: {exc.strerror}") from None
    if len(data) > limit and not allow_more:
        raise error(f"{what} {_q(path)}: larger than the limit; allowed: at most {_size(limit)}")
    return data


def check_target(
    path: str | os.PathLike[str], what: str, error: type[Exception] = ConfigError
) -> Path:
    """The real path a writer may write ``path`` to: a regular file (through symbolic links) or
    a new path in an existing folder; anything else is refused in one line, naming ``what``
    (an ``error``)."""
    p = check_path(path, what, error)
    real = Path(os.path.realpath(p))
    try:
        mode = os.stat(real).st_mode
    except FileNotFoundError:
        mode = None
    except OSError as exc:
        raise error(f"{what} {_q(p)}: cannot write: {exc.strerror}") from None
    if mode is not None:
        if not stat.S_ISREG(mode):
            raise error(
                f"{what} {_q(p)}: is {kind_of(mode)}; allowed: a regular file or a new path"
            )
        return real
    parent = real.parent
    try:
        parent_mode = os.stat(parent).st_mode
    except OSError as exc:
        raise error(
            f"{what} {_q(p)}: cannot write: its folder: {exc.strerror}; allowed: a file "
            "in an existing folder"
        ) from None
    if not stat.S_ISDIR(parent_mode):
        raise error(
            f"{what} {_q(p)}: {_q(parent)} is {kind_of(parent_mode)}, not a "
            "folder; allowed: a file in an existing folder"
        )
    return real


def check_out_dir(
    path: str | os.PathLike[str],
    what: str,
    error: type[Exception] = ConfigError,
    *,
    writable: bool = True,
) -> Path:
    """The output folder ``path``: an existing folder, or a new path whose nearest existing
    parent is a folder (that this process may write into, unless not ``writable``; the writer
    makes the rest); refused in one line naming ``what``, as an ``error``."""
    p = check_path(path, what, error)
    probe = Path(os.path.abspath(p))
    while True:
        try:
            mode = os.stat(probe).st_mode
        except FileNotFoundError:
            if probe.parent == probe:
                break
            probe = probe.parent
            continue
        except OSError as exc:
            raise error(f"{what} {_q(p)}: cannot be used: {exc.strerror}") from None
        if not stat.S_ISDIR(mode):
            shown = "" if probe == Path(os.path.abspath(p)) else f"{_q(probe)} "
            raise error(f"{what} {_q(p)}: {shown}is {kind_of(mode)}; allowed: a folder")
        if writable and not os.access(probe, os.W_OK | os.X_OK):
            raise error(
                f"{what} {_q(p)}: {_q(probe)} cannot be written into; allowed: a "
                "folder this user may write"
            )
        break
    return p


# -- writing ---------------------------------------------------------------------------------------
_AT_FDCWD = -100
_AT_SYMLINK_FOLLOW = 0x400


def _libc() -> Any:
    libc = c_library()
    return libc if hasattr(libc, "linkat") else None  # Linux, BSD


_LIBC = _libc() if hasattr(os, "O_TMPFILE") else None


def _unnamed(directory: Path, mode: int) -> int | None:
    """A file without a name in ``directory`` (Linux ``O_TMPFILE``), or None where there is
    none."""
    if _LIBC is None:
        return None
    try:
        return os.open(directory, os.O_TMPFILE | os.O_WRONLY | os.O_CLOEXEC, mode)
    except OSError:  # a file system without them
        return None


def _link(fd: int, target: Path) -> None:
    """Give the unnamed file ``fd`` the name ``target`` (replacing a file there)."""
    source = f"/proc/self/fd/{fd}".encode()
    libc = _LIBC
    if libc is None:  # pragma: no cover - _unnamed gives no fd then
        raise OSError(errno.EOPNOTSUPP, "no linkat")

    def link(dst: Path) -> None:
        if libc.linkat(_AT_FDCWD, source, _AT_FDCWD, os.fsencode(dst), _AT_SYMLINK_FOLLOW):
            code = ctypes.get_errno()
            raise OSError(code, os.strerror(code), str(dst))

    try:
        link(target)  # a new name: the file appears whole, in one step
        return
    except FileExistsError:
        pass
    tmp = target.with_name(f".{target.name}.{secrets.token_hex(4)}.tmp")
    link(tmp)
    try:
        os.replace(tmp, target)
    except OSError:
        tmp.unlink(missing_ok=True)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _umask()


def write_atomic(
    path: str | os.PathLike[str],
    write: Callable[[IO[bytes]], object],
    what: str,
    error: type[Exception] = ConfigError,
) -> Path:
    """Write ``path`` by ``write``, called with the new file (binary), so that it is whole or as
    it was.

    The target is checked by :func:`check_target` first (``what``, ``error``); see the module
    for the rest. Returns
    ``path`` (as a :class:`~pathlib.Path`).
    """
    given = check_path(path, what, error)
    target = check_target(given, what, error)
    try:
        mode = stat.S_IMODE(os.stat(target).st_mode)
    except OSError:
        mode = 0o666 & ~_UMASK
    fd = _unnamed(target.parent, mode)
    try:
        if fd is not None:
            try:
                _write_fd(fd, write, mode)
                _link(fd, target)
                return given
            except OSError as exc:
                if exc.errno not in (errno.EXDEV, errno.ENOENT, errno.EPERM, errno.EOPNOTSUPP):
                    raise
            finally:
                with contextlib.suppress(OSError):
                    os.close(fd)
        _write_named(target, write, mode)
    except OSError as exc:
        raise error(f"{what} {_q(path)}: cannot write: {exc.strerror}") from None
    return given


def _write_fd(fd: int, write: Callable[[IO[bytes]], object], mode: int) -> None:
    os.fchmod(fd, mode)
    fh = os.fdopen(fd, "wb", closefd=False)
    try:
        write(fh)
        fh.flush()
        os.fsync(fd)
    finally:
        fh.close()


def _write_named(target: Path, write: Callable[[IO[bytes]], object], mode: int) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        try:
            _write_fd(fd, write, mode)
        finally:
            os.close(fd)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text_atomic(
    path: str | os.PathLike[str],
    text: str,
    what: str,
    error: type[Exception] = ConfigError,
    *,
    encoding: str = "utf-8",
) -> Path:
    """:func:`write_atomic` of ``text`` in ``encoding`` at ``path`` (``what``, ``error`` as for
    :func:`write_atomic`)."""
    data = text.encode(encoding)
    return write_atomic(path, lambda fh: fh.write(data), what, error)


def write_csv_atomic(
    path: str | os.PathLike[str],
    rows: Callable[[Any], object],
    what: str,
    error: type[Exception] = ConfigError,
) -> Path:
    """:func:`write_atomic` of a UTF-8 CSV file at ``path``: ``rows``, called with a
    :func:`csv.writer`, writes it (``what``, ``error`` as for :func:`write_atomic`)."""

    def write(fh: IO[bytes]) -> None:
        text = io.TextIOWrapper(fh, encoding="utf-8", newline="")
        try:
            rows(csv.writer(text))
            text.flush()
        finally:
            text.detach()

    return write_atomic(path, write, what, error)
