"""Atomic file output: a file appears under its final name complete, or not at all."""

import contextlib
import os
import tempfile
from pathlib import Path


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; rename it to ``path`` on success.

    On an exception the temporary file is removed and ``path`` is left untouched.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def writable(name, path):
    """``path`` as a Path, once it can be written as a file: ValueError naming the parameter
    ``name`` when it is a directory or its directory is missing or not writable (checked
    before any work, so that nothing is computed for a file that cannot be written)."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{name} {path} is a directory; give a file's name")
    if not path.parent.is_dir():
        raise ValueError(f"{name} {path}: its directory {path.parent} does not exist")
    if not os.access(path.parent, os.W_OK):
        raise ValueError(f"{name} {path}: its directory {path.parent} is not writable")
    return path
