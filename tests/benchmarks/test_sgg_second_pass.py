"""benchmarks/sgg_second_pass.py: the tiles over the fruits, edge cuts and the merge of new fruits."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import sgg_second_pass as sp  # noqa: E402


def test_tiles_cover_the_fruits_and_stay_in_the_image() -> None:
    assert sp.tiles(np.zeros((0, 4)), 640, 360, 320, 180) == []
    one = sp.tiles(np.array([[300.0, 150.0, 340.0, 190.0]]), 640, 360, 320, 180)
    assert one == [(160, 80)]  # one tile centred on the fruit
    wide = np.array([[10.0, 20.0, 40.0, 50.0], [600.0, 300.0, 630.0, 340.0]])
    corners = sp.tiles(wide, 640, 360, 320, 180)
    assert len(corners) > 1 and all(0 <= x <= 320 and 0 <= y <= 180 for x, y in corners)
    for b in wide:  # every fruit lies wholly inside some tile
        assert any(x <= b[0] and b[2] <= x + 320 and y <= b[1] and b[3] <= y + 180 for x, y in corners)


def test_a_box_cut_by_an_inner_tile_edge_is_dropped() -> None:
    boxes = np.array([[110.0, 60.0, 140.0, 90.0],    # inside
                      [99.0, 60.0, 130.0, 90.0],     # cut by the tile's left edge (x0 = 100)
                      [390.0, 60.0, 420.0, 90.0]])   # reaches the right edge at 420 = x0 + 320
    assert sp.whole_in_tile(boxes, 100, 50, 320, 180, 640, 360).tolist() == [True, False, False]
    # at the image's own edge a box may touch the tile border
    assert sp.whole_in_tile(np.array([[0.0, 0.0, 20.0, 20.0]]), 0, 0, 320, 180, 640, 360).tolist() == [True]


def test_only_fruits_not_found_before_are_new() -> None:
    found = np.array([[10.0, 10.0, 30.0, 30.0]])
    candidates = np.array([[11.0, 11.0, 31.0, 31.0], [40.0, 10.0, 60.0, 30.0]])
    assert sp.new_fruits(found, candidates, 0.3).tolist() == [False, True]
    assert sp.new_fruits(np.zeros((0, 4)), candidates, 0.3).tolist() == [True, True]
