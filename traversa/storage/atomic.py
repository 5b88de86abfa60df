"""Every file the project writes appears whole or not at all, where it was asked to go.

The content goes to a temporary file beside its destination, which is renamed onto it only
once written, so an interrupted run never leaves a half-written dataset, model, figure or
recording. The file gets the mode a plain ``open`` would give it (0666 less the umask), not
the 0600 of a temporary file. Written through a symlink, the link stays and its target
is replaced.

Output targets are checked before the work, not after it: writable, not an input, not in
use. A run of minutes must not end in a traceback because its output cannot be written,
nor replace one of its own inputs. Writability is tried, not asked: a temporary file is
made and removed where the output will go (``os.access`` says yes to root even under
``/proc`` or on a read-only mount). A dataset folder is locked (``flock`` on the folder
itself, so no lock file joins the dataset DVC hashes) while it is written: a second
``generate`` into it says so at once.
"""

from __future__ import annotations

import fcntl
import os
import tempfile
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

from traversa.errors import TraversaError

__all__ = [
    "OutputError",
    "atomic_write",
    "check_file",
    "check_folder",
    "folder_lock",
    "refuse_inputs",
    "replacing",
]


def _default_mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


@contextmanager
def replacing(path: str | Path) -> Iterator[Path]:
    """A temporary path to write to; it replaces ``path`` when the block completes (a
    symlink's target, not the link: what the link points at gets the new content)."""
    path = Path(path)
    if path.is_symlink():
        path = path.resolve()
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        os.chmod(tmp, _default_mode())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write(path: str | Path, write: Callable[[Path], object]) -> None:
    """Call ``write(tmp_path)`` and move the result onto ``path`` only if it succeeded."""
    with replacing(path) as tmp:
        write(tmp)


# -- output targets, checked before the work ---------------------------------------------


class OutputError(TraversaError):
    """An output that cannot be written where it was asked to go."""


def _target(path: str | Path) -> Path:
    """Where writing ``path`` puts the bytes: a symlink's target (the link is kept)."""
    path = Path(path)
    return path.resolve() if path.is_symlink() else path


def _nearest_existing(folder: Path) -> Path:
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    return folder


def _why_not_writable(folder: Path) -> str | None:
    """None if a file can be made in the existing ``folder``, else the reason."""
    if not folder.is_dir():
        return f"{folder} is a file, not a folder"
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".traversa-write-test-")
    except OSError as exc:
        return f"{folder}: {exc.strerror or exc}"
    os.close(fd)
    os.unlink(tmp)
    return None


def check_file(path: str | Path, flag: str) -> None:
    """Refuse, in one line, a file output (``flag`` names it) that cannot be written once
    its missing folders are made."""
    target = _target(path)
    if target.is_dir():
        raise OutputError(f"{flag} {path}: cannot write a file there (it is a folder)")
    why = _why_not_writable(_nearest_existing(target.parent))
    if why:
        raise OutputError(f"{flag} {path}: cannot write a file there ({why})")


def check_folder(path: str | Path, flag: str) -> None:
    """Refuse, in one line, an output folder (``flag`` names it) that is a file or in
    which (or in whose nearest existing parent) no file can be made."""
    target = _target(path)
    if target.exists() and not target.is_dir():
        raise OutputError(f"{flag} {path}: cannot write a folder there (it is a file)")
    why = _why_not_writable(_nearest_existing(target))
    if why:
        raise OutputError(f"{flag} {path}: cannot write a folder there ({why})")


def refuse_inputs(outputs: Iterable[tuple[str, str | Path]], inputs: Iterable[str | Path]):
    """Refuse an output (``(flag, path)``) that is one of the run's ``inputs``: writing it
    would replace what the run reads."""
    given = {Path(p).resolve(): p for p in inputs if p is not None}
    for flag, path in outputs:
        if path is not None and Path(path).resolve() in given:
            raise OutputError(
                f"{flag} {path}: is also an input of this run ({given[Path(path).resolve()]});"
                " it would be replaced"
            )


@contextmanager
def folder_lock(folder: str | Path) -> Iterator[Path]:
    """Hold an exclusive lock on ``folder`` (made if missing) for the block; another
    holder is an OutputError at once. The lock goes with the process, whatever ends it."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    except OSError as exc:
        raise OutputError(f"{folder}: cannot make the folder ({exc.strerror or exc})") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise OutputError(
                f"{folder}: in use by another `traversa generate`; wait for it to end,"
                " or write elsewhere (--out)"
            ) from None
        except OSError:
            pass  # a file system without locks: run unlocked, as before
        yield folder
    finally:
        os.close(fd)
