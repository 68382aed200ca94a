"""Objects from pixels: a per-pixel organ classifier on RGB-D and the objects its pixels add to a
detector's output (hidden fruits in parts, a leaf behind a leaf). Beyond the paper, whose detector
sees RGB boxes only (docs/perception.md, "Objects from pixels").

:mod:`perception.pixels.net` is the classifier (torch); :mod:`perception.pixels.objects` turns its
class probabilities and the aligned depth image into added detections (numpy only).
"""
