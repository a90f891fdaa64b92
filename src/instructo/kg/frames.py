"""Which tasks' camera frames were deleted: the ``frame_pruned`` marks on their Tasked events.

A part of the graph store (``GraphStore.frames``) on the store's backend. A task's frame is the
file name its result names (``update_task`` keeps it as the task's ``frame``); the frame bound
(``storage/frames.py``) deletes old files and says which, and this records it.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

from instructo.kg import codec, cypher
from instructo.kg.backend import GraphBackend


class FrameMarks:
    """Marks on the tasks whose camera frames are gone."""

    def __init__(self, backend: GraphBackend) -> None:
        self._backend = backend

    def mark_pruned(self, names: Sequence[str], *, when: float | None = None) -> list[int]:
        """Record that the camera frames ``names`` (file names) were deleted; the seqs of their tasks.

        The tasks keep their records; each gets ``frame_pruned`` (epoch s, ``when`` or now), once."""
        params = {
            "names": [codec.name(n, "frame name") for n in names],
            "now": float(when) if when is not None else time.time(),
        }
        if not params["names"]:
            return []
        return [row[0] for row in self._backend.query(cypher.MARK_FRAMES_PRUNED, params).rows]
