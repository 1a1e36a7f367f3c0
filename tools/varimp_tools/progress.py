"""One progress bar for every long run (tqdm: rate and ETA on stderr), quiet when stderr is not a terminal
(make's logs, CI, a pipe): the tools' own lines still say what finished."""

import sys
import threading

from tqdm import tqdm


class Progress:
    """bar = Progress(n, "runs"); bar.step() from any thread; bar.close() (or use it as a context manager)."""

    def __init__(self, total, unit, desc=None):
        self._bar = tqdm(
            total=total, unit=unit, desc=desc, file=sys.stderr, disable=not sys.stderr.isatty(), dynamic_ncols=True
        )
        self._lock = threading.Lock()

    def step(self, n=1):
        with self._lock:
            self._bar.update(n)

    def close(self):
        self._bar.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
