"""Atomic file output for every tool: the data goes to a temporary file beside the target, which is
renamed over it only when complete, so a failed run never leaves a partial file."""

import contextlib
import os
import pathlib
import tempfile


@contextlib.contextmanager
def temporary_beside(path, suffix=".tmp"):
    """Yields a temporary path in path's folder; on success it replaces path, on error it is removed."""
    path = pathlib.Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=suffix)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    try:
        yield pathlib.Path(tmp)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the permissions open() would
        os.replace(tmp, path)
    finally:
        pathlib.Path(tmp).unlink(missing_ok=True)


def write_text(path, text, newline=None):
    with temporary_beside(path) as tmp:
        with open(tmp, "w", newline=newline) as f:
            f.write(text)
