"""Ctrl-C noted, not raised, while the command line imports. Standard library only: it
loads before the rest of ``mrsfd.cli``."""

from __future__ import annotations

import signal


class _DeferredSigint:
    """While imports run, Ctrl-C is only noted: a signal during an import can then not end in
    a traceback, nor inside NumPy's import, which turns it into an ImportError. The previous
    handler is back on exit; ``main`` reports a noted Ctrl-C. Main thread only (signal
    handlers live there); elsewhere it does nothing, and so it does when SIGINT is ignored
    (inherited from ``nohup ... &``: the Unix convention is that such a job goes on)."""

    noted = False

    def __enter__(self) -> _DeferredSigint:
        self.previous = None
        try:
            if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
                self.previous = signal.signal(signal.SIGINT, self._note)
        except ValueError:  # not the main thread
            pass
        return self

    @staticmethod
    def _note(*_: object) -> None:
        _DeferredSigint.noted = True

    def __exit__(self, *exc: object) -> None:
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)
