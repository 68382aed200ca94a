"""A cache of the frozen trunk's output per training image (and its mirror image).

With a backbone whose early blocks are frozen (``efficientnet_lite0``), their output does not
change during training; computing it once per image and keeping it in memory (fp16) means a
training step runs only the trainable blocks, the FPN, the RPN, the RoI heads and Motifs.
Each image is cached twice: as it is and mirrored left-right (boxes mirrored; the ontology's
predicates, ``attached_to``, ``in_front_of``, ``occluded`` and ``near``, do not depend on left
and right). The images go through the detector's own transform first (resize to the
configured sizes, normalisation), in eval mode so the resize is deterministic.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torchvision.models.detection.image_list import ImageList

from perception.model.sgg import SceneGraphModel

Target = dict[str, torch.Tensor]


@dataclass(frozen=True)
class CachedImage:
    """One (possibly mirrored) training image after the frozen part of the trunk."""

    frozen: dict[str, torch.Tensor]  # fp16 maps of EfficientNetTrunk.frozen
    image_size: tuple[int, int]  # (h, w) after the transform's resize, before padding
    padded: tuple[int, int]  # (h, w) of the padded network input
    target_t: Target  # boxes in the resized frame + labels (what torchvision's heads read)
    target: Target  # the original target (labels, colours, relations)


def mirror(image: torch.Tensor, target: Target) -> tuple[torch.Tensor, Target]:
    """The image flipped left-right and its boxes with it (x -> W - x)."""
    w = float(image.shape[-1])
    boxes = target["boxes"].clone()
    boxes[:, 0], boxes[:, 2] = w - target["boxes"][:, 2], w - target["boxes"][:, 0]
    return image.flip(-1), {**target, "boxes": boxes}


@torch.no_grad()
def cache_image(model: SceneGraphModel, image: torch.Tensor, target: Target) -> CachedImage:
    det = model.detector
    was_training = det.transform.training
    det.transform.eval()
    try:
        tv = [{"boxes": target["boxes"], "labels": target["labels"]}]
        images_t, targets_t = det.transform([image], tv)
    finally:
        det.transform.train(was_training)
    assert targets_t is not None
    frozen = det.backbone.body.frozen(images_t.tensors)
    h, w = images_t.tensors.shape[-2:]
    return CachedImage({k: v.to(torch.float16) for k, v in frozen.items()}, tuple(images_t.image_sizes[0]),
                       (int(h), int(w)), targets_t[0], target)


def build_cache(model: SceneGraphModel, data: list[tuple[torch.Tensor, Target]], mirrored: bool = True,
                progress: bool = True) -> list[CachedImage]:
    """Every training image (and its mirror) through the frozen part of the trunk, once."""
    from tqdm import tqdm

    out: list[CachedImage] = []
    for image, target in tqdm(data, desc="caching frozen features", unit="image", disable=not progress,
                              dynamic_ncols=True):
        out.append(cache_image(model, image, target))
        if mirrored:
            out.append(cache_image(model, *mirror(image, target)))
    return out


def collate(items: list[CachedImage], device: torch.device
            ) -> tuple[dict[str, torch.Tensor], ImageList, list[Target], list[Target]]:
    """A batch: the frozen maps zero-padded to the largest input, an ImageList and the targets."""
    hp = max(i.padded[0] for i in items)
    wp = max(i.padded[1] for i in items)
    cached: dict[str, torch.Tensor] = {}
    for key in items[0].frozen:
        maps = []
        for it in items:
            m = it.frozen[key].float()
            sy, sx = hp // (it.padded[0] // m.shape[-2]), wp // (it.padded[1] // m.shape[-1])
            maps.append(F.pad(m, (0, sx - m.shape[-1], 0, sy - m.shape[-2])))
        cached[key] = torch.cat(maps).to(device).contiguous(memory_format=torch.channels_last)
    # RPN's anchor generator reads only the batch's shape, dtype and device from the tensor
    images = ImageList(torch.zeros(1, 1, 1, 1, device=device).expand(len(items), 3, hp, wp),
                       [i.image_size for i in items])
    targets_t = [{k: v.to(device) for k, v in i.target_t.items()} for i in items]
    targets = [{k: v.to(device) for k, v in i.target.items()} for i in items]
    return cached, images, targets_t, targets
