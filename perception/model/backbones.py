"""The detector backbones by name: torch-free, so the CLI's parser can offer them as choices.

``efficientnet_lite0`` (ImageNet weights from PyPI; the ``cpu`` profile's default), ``resnet50``
(the paper's) and ``mobilenet_v3``. :mod:`perception.model.detector` builds each one.
"""

from __future__ import annotations

BACKBONES = ("efficientnet_lite0", "resnet50", "mobilenet_v3")
