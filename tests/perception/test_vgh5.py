"""The VG-style h5 + dicts JSON of SGG-Benchmark: round trip."""

from __future__ import annotations

import numpy as np
import pytest

from agrilogic.errors import InputError
from agrilogic.scene import Scene, scene_from_json
from perception.data.synthetic import draw_canopy


def canonical(scene: Scene) -> tuple:
    """A scene up to object renumbering: objects in order, relations by object position."""
    pos = {o.id: k for k, o in enumerate(scene.objects)}
    objs = tuple((o.cls, tuple(round(v, 2) for v in o.bbox_px), round(o.score, 4), o.attributes)
                 for o in scene.objects)
    rels = tuple(sorted((pos[r.subject], r.predicate, pos[r.object], round(r.score, 4)) for r in scene.relations))
    return objs, rels


def drawn(n: int = 3) -> list[Scene]:
    out = []
    for seed in range(n):
        raw = draw_canopy(seed)[1]
        raw["image"] = f"{raw['scene_id']}.png"
        out.append(scene_from_json(raw))
    return out


def test_vg_h5_round_trip(tmp_path):
    pytest.importorskip("h5py")
    from perception.data.vgh5 import read_vg, write_vg

    scenes = drawn()
    write_vg(scenes, tmp_path, splits={"drawn-000002": "test"})
    back = read_vg(tmp_path)
    assert [s.scene_id for s in back] == [s.scene_id for s in scenes]
    for a, b in zip(scenes, back, strict=True):
        assert [o.cls for o in a.objects] == [o.cls for o in b.objects]
        assert [o.attributes for o in a.objects] == [o.attributes for o in b.objects]
        np.testing.assert_allclose([o.bbox_px for o in a.objects], [o.bbox_px for o in b.objects], atol=1e-3)
        assert canonical(a)[1] == canonical(b)[1]
    assert [s.scene_id for s in read_vg(tmp_path, split="test")] == ["drawn-000002"]
    with pytest.raises(InputError, match="missing"):
        read_vg(tmp_path / "nowhere")
