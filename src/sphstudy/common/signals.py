"""SIGTERM and SIGHUP as an exception: ``catch_termination`` makes them raise ``Terminated`` in the
main thread, as Ctrl-C raises KeyboardInterrupt, so that a write in progress (``files.netcdf``'s
atomic writes) removes its temporary file before the process ends, and the command says in one
line what stopped it."""
import signal


class Terminated(BaseException):
    """SIGTERM or SIGHUP arrived (see ``catch_termination``); ``signum`` is the signal's number."""

    def __init__(self, signum):
        super().__init__(f"terminated by {signal.Signals(signum).name}")
        self.signum = signum


def _terminate(signum, frame):
    raise Terminated(signum)


def catch_termination():
    """Make SIGTERM and SIGHUP raise ``Terminated`` in the main thread, as Ctrl-C raises
    KeyboardInterrupt, so that a write in progress removes its temporary file before the process
    ends. Install once per process (from the main thread), before any case runs."""
    for signum in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, _terminate)
