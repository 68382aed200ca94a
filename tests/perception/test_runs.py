"""Training profiles and CLI flags -> training configurations."""

from __future__ import annotations

import argparse

import pytest

pytest.importorskip("torch")

from perception.cli import add_sgg_parser  # noqa: E402
from perception.model.runs import config_from_args, profile_config  # noqa: E402


def parse(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_sgg_parser(parser.add_subparsers(dest="command"))
    return parser.parse_args(["sgg", "train", "--data", "d", *argv])


def test_profiles():
    paper = profile_config("paper", "n", "d")
    assert paper.model.detector.backbone == "resnet50" and paper.model.detector.sizes == (600, 1000)
    assert (paper.steps, paper.batch_size, paper.lr, paper.lr_steps) == (40000, 16, 0.015, (0.5, 0.75))  # Table 1
    assert paper.model.rel_candidates is None and paper.model.motifs.pair == 4096
    cpu = profile_config("cpu", "n", "d")
    assert cpu.model.detector.backbone == "efficientnet_lite0" and cpu.model.rel_candidates is None
    assert cpu.model.detector.sizes == (360, 640) and cpu.model.detector.pretrained
    det = cpu.model.detector
    assert (det.score_thresh, det.detections_per_img, cpu.model.max_objects) == (0.01, 100, 40)
    assert (cpu.steps, cpu.batch_size, cpu.checkpoint_every) == (1200, 4, 100) and cpu.cache_features


def test_flags_override_the_profile():
    cfg = config_from_args(parse("--profile", "cpu", "--backbone", "resnet50", "--batch-size", "4",
                                 "--detector-only", "--all-splits", "--name", "laboro-fruit"))
    assert cfg.model.detector.backbone == "resnet50" and cfg.model.detector.sizes == (600, 1000)
    assert cfg.batch_size == 4 and cfg.lr == pytest.approx(0.015 * 4 / 16)
    assert cfg.relations is False and cfg.train_split is None
    assert cfg.directory.name == "laboro-fruit" and cfg.directory.parent.name == "models"
    cfg = config_from_args(parse("--min-size", "200", "--max-size", "300", "--steps", "7", "--out", "/tmp/x"))
    assert cfg.model.detector.sizes == (200, 300) and cfg.steps == 7 and str(cfg.directory) == "/tmp/x"


def test_the_relation_stage_flag():
    from agrilogic.errors import InputError

    assert config_from_args(parse()).relation_stage == 400  # the cpu profile's second stage
    assert config_from_args(parse("--relation-stage", "0")).relation_stage == 0
    assert config_from_args(parse("--profile", "tiny")).relation_stage == 0
    with pytest.raises(InputError, match="relation-stage"):
        config_from_args(parse("--relation-stage", "-1"))
