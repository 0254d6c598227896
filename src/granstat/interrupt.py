"""Compiled work that Ctrl-C and SIGTERM can stop.

Python handles a signal only between two of its own bytecode instructions, so a signal that
arrives while a numba kernel runs waits until the kernel returns: a large packing or q-model run
would ignore Ctrl-C (and the command line's SIGTERM handler) for minutes or hours.  The
kernels that can run that long release the GIL (``nogil=True``, or ``parallel=True``) and read a
*stop flag*, an element of an array they are given, at regular points of their loop (every
:data:`granstat.kernels.STOP_EVERY` steps of a packing, every layer of a q-model), where they
return with a code that says so.  :func:`run_interruptibly` runs such a kernel in a worker thread
while the calling thread waits; a signal's exception raised in the waiting thread sets the flag,
waits for the kernel to return, and propagates.  Reading the flag changes no arithmetic, so the
results are the same bits as a call in the main thread (tested).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import TypeVar

import numpy as np

T = TypeVar("T")

POLL_SECONDS = 0.1
"""Seconds between two looks of the waiting thread at its worker.  On POSIX a signal interrupts
the wait at once whatever this is; where it does not (Windows), it is handled within this time."""


def run_interruptibly(work: Callable[[], T], stop: np.ndarray, name: str = "granstat-kernel") -> T:
    """``work()`` in a worker thread named ``name``; on any exception in the calling thread while it
    waits (``KeyboardInterrupt``, the command line's SIGTERM), ``stop[...] = 1``, then wait for
    ``work`` to return and re-raise.  ``work``'s own exception is re-raised in the caller."""
    outcome: list = []
    done = threading.Event()

    def target() -> None:
        try:
            outcome.append(work())
        except BaseException as exc:  # e.g. MemoryError from an allocation inside the kernel
            outcome.append(exc)
        finally:
            done.set()

    # waits on an Event, not on Thread.join: a join interrupted by a signal marks the thread as
    # finished while it still runs (CPython 3.11), and a second join would return at once
    worker = threading.Thread(target=target, name=name, daemon=True)
    try:
        worker.start()  # inside: the worker may hold the GIL for seconds while numba loads the kernel
        while not done.wait(POLL_SECONDS):
            pass
    except BaseException:
        stop[...] = 1
        if worker.ident is not None:  # started
            done.wait()
            worker.join()
        raise
    worker.join()
    if isinstance(outcome[0], BaseException):
        raise outcome[0]
    return outcome[0]
