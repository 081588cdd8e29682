"""Writing files so that a crash never leaves half of one: ``atomic_write``.

A save that fails midway (a full disk, an interrupt, an exception while the data is produced) must
leave the file that was there before untouched. So the bytes go to a temporary file in the same
folder (the same file system, where a rename is atomic), which is flushed and synced to the disk,
and only then renamed over the target with ``os.replace``. A reader sees the old file or the new
one, never a mixture. Every file rlbook writes for a student (results, the Simulator's problems)
goes through here.

A process killed mid-write (SIGKILL, a power cut) cannot remove its temporary file. The file's
name carries the writer's process id, and the next successful save of the same target removes the
temporaries of writers that are no longer running; a live writer's is never touched.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

__all__ = ["atomic_write"]


def atomic_write(path, data) -> Path:
    """Write ``data`` to ``path`` atomically and return the path.

    ``data`` is ``bytes`` (or ``str``, written as UTF-8), or a callable that takes a binary file
    object and writes into it (``lambda f: np.savez_compressed(f, ...)``). If writing raises, the
    temporary file is removed and the previous content of ``path`` (if any) is left as it was.
    """
    if isinstance(data, str):
        data = data.encode("utf-8")
    if not (isinstance(data, (bytes, bytearray, memoryview)) or callable(data)):
        raise TypeError(f"data must be bytes, str or a callable that writes to a file, got {type(data).__name__}")
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path must be a str or a path, got {type(path).__name__}")
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise ValueError(f"path {str(path)!r}: the folder {str(folder)!r} does not exist")
    if path.is_dir():
        raise ValueError(f"path {str(path)!r} is a folder, not a file")
    fd, temporary = tempfile.mkstemp(prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb") as f:
            if callable(data):
                data(f)
            else:
                f.write(data)
            f.flush()
            os.fsync(f.fileno())
        # mkstemp makes the file readable by its owner only; give it the mode a plain open() would.
        os.chmod(temporary, _mode_for(path))
        os.replace(temporary, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temporary)
        raise
    _sync_folder(folder)
    _remove_dead_writers_temporaries(path)
    return path


def _remove_dead_writers_temporaries(path: Path) -> None:
    """Remove ``.NAME.<pid>.*.tmp`` beside ``path`` whose process ``pid`` no longer runs."""
    prefix = f".{path.name}."
    with contextlib.suppress(OSError):
        for leftover in path.parent.iterdir():
            name = leftover.name
            if not (name.startswith(prefix) and name.endswith(".tmp")):
                continue
            pid = name[len(prefix) :].split(".", 1)[0]
            if pid.isdigit() and not _running(int(pid)):
                with contextlib.suppress(OSError):
                    leftover.unlink()


def _running(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)  # signal 0: only asks whether the process exists
    except ProcessLookupError:
        return False
    except OSError:
        return True  # it exists (another user's: PermissionError), or we cannot tell: keep its file
    return True


def _mode_for(path: Path) -> int:
    if path.exists():
        return path.stat().st_mode & 0o777
    return 0o644


def _sync_folder(folder: Path):
    """Make the rename itself durable (POSIX); silently skipped where folders cannot be opened."""
    with contextlib.suppress(OSError, AttributeError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
