"""scripts/sim_dataset.py: a canopy draw that cannot be planted is skipped for the next variant (as a
campaign trial does), and a seed none of whose variants plants is one line, exit 2 (the builder faked:
no rendering)."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType, SimpleNamespace
from typing import Any

import pytest

from agrilogic.sim.situations import UnplantableDraw

ROOT = Path(__file__).resolve().parents[2]


def _load() -> ModuleType:
    spec = importlib.util.spec_from_file_location("sim_dataset", ROOT / "scripts" / "sim_dataset.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class _Scene:
    def __init__(self, variant: int, labels: tuple[str, bool]) -> None:
        self.variant, self.labels, self.closed = variant, {"task": labels[0], "cooperation": labels[1]}, False

    def close(self) -> None:
        self.closed = True


def _fake(monkeypatch: pytest.MonkeyPatch, unplantable: set[int]) -> tuple[list[int], list[_Scene]]:
    import agrilogic.sim.bundle as bundle
    import agrilogic.sim.robot_plan as robot_plan
    from agrilogic.sim.canopy import SCENARIOS, get_scenario

    intended = get_scenario(sorted(SCENARIOS)[0]).intended
    tried: list[int] = []
    written: list[_Scene] = []

    def build_scene(seed: int, scenario: str, width: int, height: int, variant: int, **_: Any) -> _Scene:
        tried.append(variant)
        if variant in unplantable:
            raise UnplantableDraw("no room on the central plant", f"{scenario} seed {seed} variant {variant}")
        return _Scene(variant, intended)

    def write_bundle(scene: _Scene, target: Path) -> Path:
        written.append(scene)
        return target

    monkeypatch.setattr(bundle, "build_scene", build_scene)
    monkeypatch.setattr(bundle, "write_bundle", write_bundle)
    monkeypatch.setattr(robot_plan, "load_arms", lambda *a, **k: SimpleNamespace(mjcf=None))
    return tried, written


def test_an_unplantable_draw_is_skipped_for_the_next_variant(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    tried, written = _fake(monkeypatch, unplantable={0})
    assert _load().main(["--out", str(tmp_path), "--scenes", "1"]) == 0
    assert tried == [0, 1] and [s.variant for s in written] == [1] and written[0].closed


def test_a_seed_with_no_plantable_variant_is_one_line_exit_2(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    tried, written = _fake(monkeypatch, unplantable=set(range(16)))
    assert _load().main(["--out", str(tmp_path), "--scenes", "1"]) == 2
    err = capsys.readouterr().err
    assert tried == list(range(16)) and not written
    assert err.count("\n") == 1 and "no canopy variant could be planted" in err


def test_scenarios_cycle_in_the_order_given(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    import agrilogic.sim.bundle as bundle

    _fake(monkeypatch, unplantable=set())
    drawn: dict[int, str] = {}
    inner = bundle.build_scene

    def build_scene(seed: int, scenario: str, *a: Any, **k: Any) -> _Scene:
        drawn[seed] = scenario
        return inner(seed, scenario, *a, **k)

    monkeypatch.setattr(bundle, "build_scene", build_scene)
    picked = "ripe_leaf_occluded,dense_unripe_occluded"
    assert _load().main(["--out", str(tmp_path), "--scenes", "3", "--scenarios", picked, "--first-seed", "5"]) == 0
    assert drawn == {5: "ripe_leaf_occluded", 6: "dense_unripe_occluded", 7: "ripe_leaf_occluded"}

def test_an_unknown_scenario_is_one_line_exit_2(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    tried, written = _fake(monkeypatch, unplantable=set())
    assert _load().main(["--out", str(tmp_path), "--scenes", "1", "--scenarios", "ripe_free,tomato_rain"]) == 2
    err = capsys.readouterr().err
    assert not tried and not written
    assert err.count("\n") == 1 and "unknown scenario(s) tomato_rain" in err
