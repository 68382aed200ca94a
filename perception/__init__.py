"""Perception: images -> scene graphs in the core format (paper Section 3.2).

* :mod:`perception.evaluate` (numpy): the standard SGG evaluation, Table 6.
* :mod:`perception.noise` (numpy): the perception error model and its presets.
* :mod:`perception.data`: COCO (+ relationships), VG-h5, SGG-Benchmark predictions, Laboro.
* :mod:`perception.model` (torch): Faster R-CNN-FPN + Neural Motifs + colour head; train, predict.
* :mod:`perception.cli`: ``agrilogic sgg ...``.

Nothing here imports torch at import time; see docs/perception.md.
"""
