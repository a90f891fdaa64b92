"""What instructo keeps on disk beside the graph: bounded folders of camera frames."""

from instructo.storage.frames import FrameBound, prune

__all__ = ["FrameBound", "prune"]
