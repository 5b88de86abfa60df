"""traversa: learning the traversability affordance from range images (Ugur et al. 2007).

Importing the package first gives numba's on-disk cache (``cache=True`` in
``traversa.perception.plane_fit``) a writable folder: numba refuses to compile a cached
function at all when neither the package's ``__pycache__`` nor the user's cache folder can
be written (a read-only install, no writable home), even when the cache is already built.
"""

import os as _os
import tempfile as _tempfile
from pathlib import Path as _Path


def _writable(folder: _Path) -> bool:
    """Whether a file can be made in ``folder`` (made if missing): tried, not asked."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = _tempfile.mkstemp(dir=folder, prefix=".traversa-write-test-")
    except OSError:
        return False
    _os.close(fd)
    _os.unlink(tmp)
    return True


def numba_cache_dir(package: _Path, user_cache: _Path) -> str | None:
    """The folder to give numba as NUMBA_CACHE_DIR, or None when one of its own defaults
    (the ``__pycache__`` beside the sources, then the user's cache) can be written."""
    if _writable(package / "perception" / "__pycache__") or _writable(user_cache):
        return None
    return str(_Path(_tempfile.gettempdir()) / f"traversa-numba-cache-{_os.getuid()}")


def _user_cache() -> _Path:
    """numba's user-wide cache folder, as its appdirs finds it on Linux."""
    return _Path(_os.getenv("XDG_CACHE_HOME", _os.path.expanduser("~/.cache"))) / "numba"


if "NUMBA_CACHE_DIR" not in _os.environ:
    _dir = numba_cache_dir(_Path(__file__).parent, _user_cache())
    if _dir is not None:
        _os.environ["NUMBA_CACHE_DIR"] = _dir
