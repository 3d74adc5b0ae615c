"""A run directory that appears whole: staged, then swapped into place; one writer at a time.

``impactpb run CONFIG --out DIR`` writes through :class:`RunDirectory`:

* **one writer**: ``DIR.lock`` (a sibling of DIR) is created exclusively and holds the
  writer's pid. A second writer finds it and stops with :class:`RunDirBusyError` (an
  :class:`~impactpb.errors.InputError`: the CLI exits 2), unless it was asked to overwrite.
  A lock whose pid no longer runs is stale and taken over; :func:`remove_stale_lock` deletes
  one that a writer killed after its commit left beside a complete DIR.
* **whole or nothing**: everything is written into a staging sibling ``.DIR.staging-<pid>``
  and :meth:`RunDirectory.commit` puts it in place: a new DIR by one ``rename``, an existing
  one by an atomic exchange of the two directories (Linux ``renameat2(RENAME_EXCHANGE)``),
  after which the previous content, stale files included, is deleted. At any moment, even
  after a SIGKILL, DIR is either the complete previous run or the complete new one. Where
  the exchange is not available, DIR is first renamed aside (a kill between the two renames
  leaves DIR missing and the previous run in ``.DIR.previous-<pid>``, never a mix; the next
  writer restores it). The next writer also removes the staging directories of killed ones.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import os
import shutil
from pathlib import Path
from types import TracebackType

from impactpb.errors import InputError

__all__ = ["RunDirBusyError", "RunDirectory", "remove_stale_lock"]

_RENAME_EXCHANGE = 2  # linux/fs.h
_AT_FDCWD = -100


class RunDirBusyError(InputError):
    """Another live process is writing the same run directory."""


def _pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # pragma: no cover - another user's live process
        return True
    return True


def _lock_owner(lock: Path) -> int | None:
    """The pid written in ``lock`` (-1 if empty), None if it cannot be read."""
    try:
        return int(lock.read_text().strip() or "-1")
    except (OSError, ValueError):
        return None


def _live_owner(lock: Path) -> int | None:
    """The pid holding ``lock`` if that process still runs, else None (a stale lock)."""
    owner = _lock_owner(lock)
    return owner if owner is not None and _pid_alive(owner) else None


def _lock_file(directory: Path) -> Path:
    """The lock ``DIR.lock`` of a run directory DIR."""
    return directory.with_name(directory.name + ".lock")


def remove_stale_lock(directory: str | Path) -> bool:
    """Delete ``DIR.lock`` if the process that holds it no longer runs; True if deleted.

    A writer killed between its commit and its release (a SIGKILL) leaves the lock beside
    a complete DIR, which a resumed sweep does not write again, so no later writer would
    take the lock over.
    """
    lock = _lock_file(Path(directory))
    if not lock.exists() or _live_owner(lock) is not None:
        return False
    with contextlib.suppress(FileNotFoundError):
        lock.unlink()
    return True


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two existing paths (Linux renameat2); False where unsupported."""
    name = ctypes.util.find_library("c")
    if name is None:  # pragma: no cover - not glibc
        return False
    libc = ctypes.CDLL(name, use_errno=True)
    renameat2 = getattr(libc, "renameat2", None)
    if renameat2 is None:  # pragma: no cover - glibc < 2.28
        return False
    res = renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    if res == 0:
        return True
    errno = ctypes.get_errno()
    if errno in (22, 38, 95):  # EINVAL, ENOSYS, EOPNOTSUPP: the file system cannot
        return False
    raise OSError(errno, os.strerror(errno), str(b))


def _rename_if_absent(src: Path, dst: Path) -> bool:
    """Rename ``src`` to ``dst``; False if ``dst`` appeared meanwhile (another writer)."""
    try:
        os.rename(src, dst)
    except OSError as err:
        if err.errno in (17, 39):  # EEXIST, ENOTEMPTY
            return False
        raise
    return True


class RunDirectory:
    """Exclusive, atomic writing of one run directory (see the module docstring).

    Use as a context manager: ``with RunDirectory(out, overwrite) as run: write into
    run.staging; run.commit()``. Leaving the block without :meth:`commit` (an exception)
    removes the staging directory and leaves DIR as it was.

    Args:
        path: The run directory DIR.
        overwrite: Write even when another live process holds the lock.

    Attributes:
        path: DIR.
        staging: Where the run is written before :meth:`commit`.
        lock: The lock file ``DIR.lock``.
    """

    def __init__(self, path: str | Path, overwrite: bool = False) -> None:
        self.path = Path(path)
        self.overwrite = overwrite
        pid = os.getpid()
        self.lock = _lock_file(self.path)
        self.staging = self.path.with_name(f".{self.path.name}.staging-{pid}")
        self._previous = self.path.with_name(f".{self.path.name}.previous-{pid}")
        self._locked = False
        self.committed = False

    def __enter__(self) -> RunDirectory:
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._acquire()
            self._sweep()
            shutil.rmtree(self.staging, ignore_errors=True)
            self.staging.mkdir()
        except OSError as err:
            self._release()
            raise InputError(f"{err.filename or self.path}: cannot write the run: "
                             f"{err.strerror or err}") from err
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        shutil.rmtree(self.staging, ignore_errors=True)
        self._release()

    def _acquire(self) -> None:
        """Create the lock exclusively (a stale one is taken over)."""
        for _ in range(3):
            try:
                fd = os.open(self.lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                owner = _live_owner(self.lock)
                if owner is not None and owner != os.getpid():
                    if self.overwrite:
                        return  # the caller asked to write anyway: the last commit wins
                    raise RunDirBusyError(
                        f"{self.path}: another run (pid {owner}) is writing this directory "
                        f"(lock {self.lock}); choose another --out, wait, or pass --overwrite"
                    ) from None
                with contextlib.suppress(FileNotFoundError):
                    self.lock.unlink()  # stale: its writer is gone
                continue
            with os.fdopen(fd, "w") as fh:
                fh.write(f"{os.getpid()}\n")
            self._locked = True
            return
        raise RunDirBusyError(f"{self.path}: cannot take the lock {self.lock}")

    def _sweep(self) -> None:
        """Remove what killed writers left: staging directories; restore a set-aside run."""
        name = self.path.name
        for kind in ("previous", "staging"):
            for left in self.path.parent.glob(f".{name}.{kind}-*"):
                try:
                    pid = int(left.name.rsplit("-", 1)[1])
                except ValueError:
                    continue
                if pid == os.getpid() or _pid_alive(pid):
                    continue
                if kind == "previous" and not self.path.exists():
                    os.rename(left, self.path)  # killed between the two renames: restore
                else:
                    shutil.rmtree(left, ignore_errors=True)

    def _owner(self) -> int | None:
        return _lock_owner(self.lock)

    def _release(self) -> None:
        if self._locked and self._owner() == os.getpid():
            with contextlib.suppress(FileNotFoundError):
                self.lock.unlink()
        self._locked = False

    def commit(self) -> Path:
        """Put the staged run in place of DIR (atomically); returns DIR.

        Raises:
            InputError: The file system refused (the message names the path).
        """
        try:
            if self.path.exists() and not self.path.is_dir():
                raise InputError(f"{self.path}: exists and is not a run directory")
            if not self.path.exists() and _rename_if_absent(self.staging, self.path):
                pass
            elif _exchange(self.staging, self.path):
                shutil.rmtree(self.staging)  # now holds the previous run
            else:  # pragma: no cover - file systems without RENAME_EXCHANGE
                os.rename(self.path, self._previous)
                os.rename(self.staging, self.path)
                shutil.rmtree(self._previous)
        except OSError as err:
            raise InputError(f"{err.filename or self.path}: cannot write the run: "
                             f"{err.strerror or err}") from err
        self.committed = True
        return self.path
