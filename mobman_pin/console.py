"""What the commands print besides their results: warnings as one line each; signals as a request to stop."""

from __future__ import annotations

import signal
import sys
import warnings
from collections.abc import Iterator
from contextlib import contextmanager


def _one_line(message: Warning | str, *args: object, **kwargs: object) -> None:
    print(f"warning: {message}", file=sys.stderr)


@contextmanager
def one_line_warnings() -> Iterator[None]:
    """Inside, a warning (an URDF's unphysical inertias) prints as one ``warning:`` line, without a source line."""
    with warnings.catch_warnings():
        warnings.showwarning = _one_line
        yield


#: the most arguments a command takes: argparse's cost grows as their square (60 000 --free took 50 s), and no
#: robot has more than 300 movable joints to --lock or --free
MAX_ARGUMENTS = 2000


def check_argument_count(prog: str, argv: list[str] | None) -> None:
    """Exit 2 with one ``error:`` line when ``argv`` (None: ``sys.argv[1:]``) holds more than :data:`MAX_ARGUMENTS`."""
    n = len(sys.argv) - 1 if argv is None else len(argv)
    if n > MAX_ARGUMENTS:
        print(f"{prog}: error: {n} arguments, more than the {MAX_ARGUMENTS} it takes: put the joints and options in a "
              "scenario file (--scenario)", file=sys.stderr)  # fmt: skip
        raise SystemExit(2)


class SignalStop(BaseException):
    """SIGINT or SIGTERM before the simulation started (a BaseException, like KeyboardInterrupt: no handler swallows it)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class StopSignals:
    """SIGINT and SIGTERM as a request to stop, for a command that must keep what it computed.

    Before :meth:`defer` a signal raises :class:`SignalStop` at once (nothing computed is lost: planning or
    compiling); after it, the signal is only noted, and :meth:`requested` (the run's ``should_stop``)
    turns true, so the run ends at its next step boundary and its outputs are written. A second signal
    while deferred is noted the same way. Use as a context manager: the previous handlers come back
    on exit. Outside the main thread (where Python cannot install handlers) it does nothing.
    """

    def __init__(self) -> None:
        self.signum: int | None = None
        self.note = ""  #: what is kept, for the message of a signal after :meth:`resume`
        self._deferred = False
        self._previous: dict[int, object] = {}

    def __enter__(self) -> StopSignals:
        import threading

        if threading.current_thread() is threading.main_thread():
            for s in (signal.SIGINT, signal.SIGTERM):
                self._previous[s] = signal.signal(s, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        for s, handler in self._previous.items():
            signal.signal(s, handler)  # type: ignore[arg-type]

    def _handle(self, signum: int, frame: object) -> None:
        if self.signum is None:
            self.signum = signum
        if not self._deferred:
            raise SignalStop(signum)

    def defer(self) -> None:
        """From now on a signal only asks to stop (:meth:`requested`)."""
        self._deferred = True

    def resume(self, note: str = "") -> None:
        """From now on a signal raises :class:`SignalStop` again (a long step after the results are kept); ``note`` says what is kept."""
        self._deferred = False
        self.note = note

    def requested(self) -> bool:
        """Whether a signal came."""
        return self.signum is not None

    @property
    def name(self) -> str:
        """The signal's name (SIGINT, SIGTERM); '' before one came."""
        return "" if self.signum is None else signal.Signals(self.signum).name

    @property
    def exit_code(self) -> int:
        """128 + the signal's number (130 for SIGINT, 143 for SIGTERM), as a shell reports it."""
        return 128 + (self.signum or 0)
