"""The one event type of the package, and reading and writing event files.

An event stream is a 1-D numpy structured array of :data:`EVENT_DTYPE`, sorted by time:

==== ======== ===============================================
t    int64    timestamp in microseconds
x    uint16   column in pixels, 0 at the left
y    uint16   row in pixels, 0 at the top
p    int8     polarity: 1 for ON (brighter), 0 for OFF (darker)
==== ======== ===============================================
"""

from __future__ import annotations

import numpy as np

__all__ = ["EVENT_DTYPE", "empty_events"]

EVENT_DTYPE = np.dtype([("t", np.int64), ("x", np.uint16), ("y", np.uint16), ("p", np.int8)])


def empty_events() -> np.ndarray:
    """A zero-length event array."""
    return np.empty(0, dtype=EVENT_DTYPE)
