"""More than one view of a scene: perceived scene graphs of two camera poses fused by 3-D position
(:mod:`perception.views.fuse`); numpy only, no torch."""

from perception.views.fuse import MATCH_M, Fusion, align_view, fuse_views, match_objects, with_unseen

__all__ = ["MATCH_M", "Fusion", "align_view", "fuse_views", "match_objects", "with_unseen"]
