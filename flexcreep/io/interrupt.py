"""SIGINT and SIGTERM end a run cleanly: after its last complete step, with its outputs.

:func:`install` (the command line calls it) makes both signals raise :class:`Interrupted`.
Inside :func:`deferred` (the time loop) a signal only records the request, and the loop
asks :func:`requested` once per step, so that it stops between steps, never inside an
output write, and, on several ranks, at the same step on all of them.
"""

from __future__ import annotations

import signal
from contextlib import contextmanager

from mpi4py import MPI


class Interrupted(BaseException):
    """A run stopped by a signal. Like KeyboardInterrupt (which SIGINT raises without
    :func:`install`), not an Exception: handlers of numerical failures let it pass."""

    def __init__(self, signum: int = signal.SIGINT):
        self.signum = int(signum)
        super().__init__(f"interrupted by {signal.Signals(signum).name}")

    @property
    def exit_code(self) -> int:
        return 128 + self.signum  # the shell's convention: 130 for SIGINT, 143 for SIGTERM


_state = {"deferred": 0, "requested": None}


def _handler(signum, frame):
    _state["requested"] = signum
    if not _state["deferred"]:
        raise Interrupted(signum)


def install() -> None:
    """SIGINT and SIGTERM raise Interrupted (outside :func:`deferred`). System calls the signal
    interrupts are restarted: HDF5 fails a write that a signal interrupts."""
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, _handler)
        signal.siginterrupt(signum, False)


@contextmanager
def deferred():
    """Within, a signal waits for :func:`requested` to be asked."""
    _state["deferred"] += 1
    try:
        yield
    finally:
        _state["deferred"] -= 1


def requested(comm: MPI.Comm = MPI.COMM_WORLD) -> Interrupted | None:
    """The interruption any rank received (agreed over ``comm``: one small allreduce per
    call on several ranks), or None."""
    signum = _state["requested"] or 0
    if comm.size > 1:
        signum = comm.allreduce(signum, op=MPI.MAX)
    return Interrupted(signum) if signum else None
