"""Native numerical libraries set up for traversa: BLAS on one thread wherever traversa
runs its own parallelism or times itself, and numba (``from traversa.blas import numba``)
with a cache folder it can write."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from threadpoolctl import threadpool_limits


def one_thread():
    """A context (or, not exited, a setting for the process's life) with BLAS on one thread.

    traversa parallelises with processes (episodes, walks) and threads (ReliefF) of its
    own, and OpenBLAS's threads only oversubscribe this 2-core machine: the ray caster's
    small float32 cone-test products waited for the other core (150 episodes, 2 workers:
    10 s instead of 15-17 s; 7.8 ms instead of 0.12 ms for 7,300 rays under load). The
    values are the same either way: OpenBLAS splits a product's outputs, not its sums.
    """
    return threadpool_limits(limits=1, user_api="blas")


def _writable(folder: Path) -> bool:
    """Whether a file can be made in ``folder`` (made if missing): tried, not asked."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".traversa-write-test-")
    except OSError:
        return False
    os.close(fd)
    os.unlink(tmp)
    return True


def numba_cache_dir(sources: list[Path], user_cache: Path) -> str | None:
    """The folder to give numba as its cache, or None when its own defaults can be
    written: the ``__pycache__`` beside each of the compiled ``sources``, or else
    ``user_cache``."""
    if all(_writable(folder / "__pycache__") for folder in sources) or _writable(user_cache):
        return None
    return str(Path(tempfile.gettempdir()) / f"traversa-numba-cache-{os.getuid()}")


def _user_cache() -> Path:
    """numba's user-wide cache folder, as its appdirs finds it on Linux."""
    return Path(os.getenv("XDG_CACHE_HOME", os.path.expanduser("~/.cache"))) / "numba"


def __getattr__(name: str):
    """``numba``, imported with a writable cache folder: numba refuses to compile a
    ``cache=True`` function at all when neither the package's ``__pycache__`` nor the
    user's cache folder can be written (a read-only install, no writable home), even
    when the cache is already built."""
    if name != "numba":
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    folder = None
    if "NUMBA_CACHE_DIR" not in os.environ:  # set, even empty: the user decided
        package = Path(__file__).parent
        folder = numba_cache_dir([package / "perception", package / "learning"], _user_cache())
        if folder is not None:
            os.environ["NUMBA_CACHE_DIR"] = folder
    import numba

    if folder is not None:  # numba read its configuration before, if imported already
        numba.config.CACHE_DIR = folder
    return numba
