"""Perception: the scene-graph generator (Neural Motifs). Not built yet; see the open perception issue."""
