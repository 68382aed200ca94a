"""The Foxglove layout and the RViz configuration of docs/ros.md: well-formed, every panel the
layout places is configured, and they show the topics the recordings have (the viewers
themselves do not run here)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from agrilogic.ros import topics as t
from agrilogic.ros.decisions import DECISION_TYPES

DOCS = Path(__file__).resolve().parents[2] / "docs"


def _leaves(node: Any) -> list[str]:
    if isinstance(node, str):
        return [node]
    assert set(node) >= {"first", "second", "direction"}, node
    assert node["direction"] in ("row", "column")
    return _leaves(node["first"]) + _leaves(node["second"])


def test_the_foxglove_layout_places_configured_panels_on_our_topics() -> None:
    layout = json.loads((DOCS / "foxglove" / "agrilogic_layout.json").read_text(encoding="utf-8"))
    assert set(layout) >= {"configById", "layout", "globalVariables", "userNodes", "playbackConfig"}
    panels = _leaves(layout["layout"])
    assert sorted(panels) == sorted(layout["configById"])  # every panel placed and configured, once
    kinds = {p.split("!", 1)[0] for p in panels}
    assert kinds >= {"Image", "3D", "RawMessages"}
    config = layout["configById"]
    image = next(config[p] for p in panels if p.startswith("Image!"))["imageMode"]
    assert (image["imageTopic"], image["calibrationTopic"]) == (t.SIM_RGB, t.SIM_INFO)
    assert t.OUT_BOXES in image["annotations"]
    scene = next(config[p] for p in panels if p.startswith("3D!"))
    assert scene["topics"][t.OUT_MARKERS]["visible"] is True and scene["followTf"] == t.BASE_FRAME
    raw = {config[p]["topicPath"].split(".", 1)[0] for p in panels if p.startswith("RawMessages!")}
    assert raw >= {t.OUT_PLAN, t.OUT_VERDICT, t.OUT_SCENE} and raw <= set(DECISION_TYPES)


def test_the_rviz_configuration_shows_the_markers_in_base_link() -> None:
    yaml = pytest.importorskip("yaml")
    config = yaml.safe_load((DOCS / "rviz" / "agrilogic.rviz").read_text(encoding="utf-8"))
    manager = config["Visualization Manager"]
    assert manager["Global Options"]["Fixed Frame"] == t.BASE_FRAME
    shown = {d["Class"]: d.get("Topic", {}).get("Value") for d in manager["Displays"]}
    assert shown["rviz_default_plugins/MarkerArray"] == t.OUT_MARKERS
    assert shown["rviz_default_plugins/Image"] == t.SIM_RGB
    assert "rviz_default_plugins/TF" in shown


def test_docs_ros_names_every_topic_it_documents() -> None:
    text = (DOCS / "ros.md").read_text(encoding="utf-8")
    for topic in [*DECISION_TYPES, t.SIM_RGB, t.SIM_DEPTH, t.SIM_INFO, t.TF_STATIC, t.JOINT_STATES,
                  "/agrilogic/trajectory/right"]:
        assert f"`{topic}`" in text, topic
    assert "foxglove/agrilogic_layout.json" in text and "rviz/agrilogic.rviz" in text
