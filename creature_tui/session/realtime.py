"""Best effort: real-time scheduling for the link engine's thread, where this user may have it.

What makes a frame late on a busy machine is the engine waiting for a CPU after it wakes;
SCHED_FIFO removes that wait. It is asked for where permitted (root, CAP_SYS_NICE, an
`rtprio` limit) and never an error where not: the engine then runs as it is.
"""

from __future__ import annotations

import os

FIFO_PRIORITY = 10  # above normal tasks, below the kernel's own real-time threads
REALTIME_KIND = "realtime"  # the kind of the Notice that says what the engine got


def raise_priority(enabled: bool) -> str:
    """Ask for SCHED_FIFO for the calling thread; one line saying what it got."""
    if not enabled:
        return "link engine: normal scheduling (--no-realtime)"
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(FIFO_PRIORITY))
    except (AttributeError, OSError) as err:
        why = getattr(err, "strerror", None) or "not available here"
        return f"link engine: normal scheduling (real-time refused: {why})"
    return f"link engine: real-time scheduling (SCHED_FIFO, priority {FIFO_PRIORITY})"
