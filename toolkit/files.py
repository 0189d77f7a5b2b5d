"""Atomic writes and run locks: an output file is either complete or absent, never half-written
(an interrupted run or a failed write leaves the previous file, or none, and no temporary behind),
and two runs never write into one folder at once."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from toolkit.errors import ToolkitError

_UMASK = os.umask(0)  # read once (setting it is the only way to read it), restored at once
os.umask(_UMASK)


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A uniquely named temporary sibling of `path` (same suffix, so format-sniffing writers
    work; unique, so concurrent writers never share it) renamed onto `path` when the block
    succeeds and removed when it fails. File-system failures are one ToolkitError naming `path`."""
    path = check_writable(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}", dir=path.parent)
    except OSError as exc:
        raise ToolkitError(str(path), f"cannot write ({exc.strerror or exc})") from None
    os.fchmod(fd, 0o666 & ~_UMASK)  # mkstemp makes 0600; a result file gets the usual permissions
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        tmp.replace(path)
    except OSError as exc:
        raise ToolkitError(str(path), f"cannot write ({exc.strerror or exc})") from None
    finally:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:  # the folder became unwritable: the error above is the one to report
            pass


def check_writable(path: str | Path) -> Path:
    """`path` as a file to write: not a folder, and no file where one of its folders must be
    (mkdir's "File exists" named neither); callers check before their work, not after it."""
    path = Path(path)
    if path.is_dir():
        raise ToolkitError(str(path), "is a directory, not a file to write")
    blocked = next((p for p in reversed(path.parents) if p.exists() and not p.is_dir()), None)
    if blocked is not None:
        raise ToolkitError(str(path), f"cannot write: {blocked} is a file, not a folder")
    return path


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write a text file atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


@contextmanager
def run_lock(folder: Path) -> Iterator[None]:
    """Hold `folder/.lock` (created exclusively, holding our pid) while a run writes there; a second
    run is refused with one line. A lock whose process is gone is stale and taken over."""
    lock = folder / ".lock"
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            break
        except FileExistsError:
            owner = _lock_owner(lock)
            if owner and _alive(owner):
                raise ToolkitError(str(folder), f"another run (pid {owner}) is writing here; wait for it "
                                   f"or use another --out") from None
            lock.unlink(missing_ok=True)
        except OSError as exc:
            raise ToolkitError(str(folder), f"cannot write ({exc.strerror or exc})") from None
    else:
        raise ToolkitError(str(folder), "cannot take the run lock")
    try:
        os.write(fd, str(os.getpid()).encode())
        os.close(fd)
        yield
    finally:
        lock.unlink(missing_ok=True)


def _lock_owner(lock: Path) -> int:
    try:
        return int(lock.read_text().strip() or 0)
    except (OSError, ValueError):
        return 0


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def read_toml(path: Path, kind: str) -> dict:
    """A TOML file as a dict; a missing file or bad TOML is one error naming the file."""
    if not path.is_file():
        raise ToolkitError(str(path), f"{kind} file not found")
    import tomllib  # here: a render that reads no TOML does not import it (start-up)

    try:  # TOML is UTF-8; a byte-order mark (Windows editors write one) is skipped
        return tomllib.loads(path.read_text(encoding="utf-8-sig"))
    except UnicodeDecodeError as exc:
        raise ToolkitError(str(path), f"not UTF-8, as TOML must be (byte {exc.start}: {exc.reason})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ToolkitError(str(path), f"invalid TOML ({exc})") from None
