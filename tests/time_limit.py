"""A clock for fuzz tests: each case must end within its time, or it fails instead of hanging."""

from __future__ import annotations

import signal
import time
from collections.abc import Iterator
from contextlib import contextmanager


class CaseTooSlow(AssertionError):
    """A fuzz case ran past its time limit."""


@contextmanager
def within(limit_s: float) -> Iterator[None]:
    """Fail the enclosed case with :class:`CaseTooSlow` once it runs past ``limit_s`` seconds.

    A real-time interval timer interrupts even a loop that never returns (main thread only); the
    elapsed time is also checked at the end, for a case that ends just past its limit.
    """

    def expire(signum, frame):
        raise CaseTooSlow(f"the case ran past its limit of {limit_s:g} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, limit_s)
    t0 = time.perf_counter()
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)
    elapsed_s = time.perf_counter() - t0
    if elapsed_s > limit_s:
        raise CaseTooSlow(f"the case took {elapsed_s:.2f} s, its limit is {limit_s:g} s")
