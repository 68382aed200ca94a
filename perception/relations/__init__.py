"""Relation sources for predicted scene graphs: ``learned`` (the model's head, RGB only),
``geometric`` (boxes + the aligned depth image) and ``fused`` (both, calibrated on validation).

Beyond the paper, whose Motifs head sees RGB only (docs/perception.md, "Relations from
geometry"). :func:`apply_source` is the entry point; numpy only, no torch.
"""

from perception.relations.depth import DepthView, load_camera, load_depth
from perception.relations.source import DEFAULT_SOURCE, SOURCES, apply_source, check_source, resolve_source

__all__ = ["DEFAULT_SOURCE", "SOURCES", "DepthView", "apply_source", "check_source", "load_camera", "load_depth",
           "resolve_source"]
