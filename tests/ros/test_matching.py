"""Frame selection (--at, --every, all) and partners matched by stamp within the tolerance."""

from __future__ import annotations

import pytest

from agrilogic.errors import InputError
from agrilogic.ros.matching import match, nearest, partner, select
from agrilogic.ros.reader import Stamped

MS = 10**6


def _stamps(*ms: int) -> list[Stamped]:
    return [Stamped(t * MS, t * MS, k) for k, t in enumerate(ms)]


def test_select_every_at_and_all() -> None:
    rgb = _stamps(0, 100, 200, 300, 400)
    assert [s.index for s in select(rgb, 0)] == [0, 1, 2, 3, 4]
    assert [s.index for s in select(rgb, 0, every=2)] == [0, 2, 4]
    assert [s.index for s in select(rgb, 0, at_s=(0.31, 0.09, 0.1))] == [1, 3]
    with pytest.raises(InputError, match="--at: 9 s is outside"):
        select(rgb, 0, at_s=(9.0,))
    with pytest.raises(InputError, match="--every: must be >= 1"):
        select(rgb, 0, every=0)
    with pytest.raises(InputError, match="give one of them"):
        select(rgb, 0, at_s=(0.1,), every=2)


def test_nearest_and_the_tolerance() -> None:
    depth = _stamps(0, 98, 210)
    frame = Stamped(100 * MS, 100 * MS, 1)
    assert nearest(depth, 100 * MS) == depth[1]
    assert partner(depth, frame, "/d", 0.017, 0) == depth[1]
    with pytest.raises(InputError) as err:
        partner(depth, frame, "/d", 0.001, 0)
    assert err.value.one_line().startswith("/d: no message within 0.001 s of the colour frame stamped 0.100 s")
    with pytest.raises(InputError, match="/d: has no messages"):
        partner([], frame, "/d", 0.017, 0)


def test_a_single_camera_info_goes_with_every_frame() -> None:
    rgb, depth, info = _stamps(0, 100, 200), _stamps(0, 100, 200), _stamps(0)
    refs = match(rgb, depth, info, {"rgb": "/c", "depth": "/d", "info": "/i", "depth_info": None}, 0.017, 0)
    assert [(r.rgb.index, r.depth.index, r.info.index) for r in refs] == [(0, 0, 0), (1, 1, 0), (2, 2, 0)]
    with pytest.raises(InputError, match="^/i: no message within"):
        match(rgb, depth, _stamps(0, 5), {"rgb": "/c", "depth": "/d", "info": "/i"}, 0.017, 0)
