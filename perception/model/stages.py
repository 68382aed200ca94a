"""Two-stage training in one command: the detector and the heads, then the relations on a frozen detector.

The ``cpu`` profile trains in two stages (docs/perception.md, "A second stage for the relations"):

1. the detector (Eqs. 8-10), Motifs (Eqs. 11-14) and the colour head jointly, on the cached trunk;
2. the detector frozen, Motifs and the relation and colour heads again, each pair labelled with its
   rarest predicate in the training split and the predicate loss weighted by (n_max / n_r) ** alpha.

:func:`train_stages` runs both from one :class:`~perception.model.train.TrainConfig` whose
``relation_stage`` holds the second stage's steps. Stage 1 lives in ``RUN/detector/``, stage 2 (the
model a user names) in ``RUN/`` itself; each resumes on its own, and a finished stage is skipped.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from perception.model.train import CHECKPOINT, TrainConfig, TrainResult, read_checkpoint, train

#: The first stage's folder inside the run.
STAGE1_DIR = "detector"


@dataclass(frozen=True)
class RelationStage:
    """The second stage's settings (the shipped ``sim-motifs``'s: docs/perception.md).

    Attributes:
        balance: alpha of the predicate loss weights (n_max / n_r) ** alpha.
        pair_label: the label of a pair with several predicates (``rarest`` in the training split).
        checkpoint_every: steps between resumable checkpoints.
    """

    balance: float = 0.5
    pair_label: str = "rarest"
    checkpoint_every: int = 50


def stage_configs(cfg: TrainConfig, stage: RelationStage | None = None) -> tuple[TrainConfig, TrainConfig | None]:
    """The configurations of the two stages (the second is None for a one-stage run).

    A run has a second stage when ``cfg.relation_stage`` > 0, it learns relations, and it is not
    itself a second stage (``freeze_detector``).
    """
    if cfg.relation_stage <= 0 or cfg.freeze_detector or cfg.relations is False:
        return replace(cfg, relation_stage=0), None
    stage = stage or RelationStage()
    first = replace(cfg, relation_stage=0, out_dir=str(cfg.directory / STAGE1_DIR))
    second = replace(cfg, relation_stage=0, out_dir=str(cfg.directory), steps=cfg.relation_stage,
                     freeze_detector=True, relation_balance=stage.balance, pair_label=stage.pair_label,
                     checkpoint_every=min(stage.checkpoint_every, cfg.relation_stage))
    return first, second


def finished(run: Path, steps: int) -> bool:
    """Whether the run folder holds a checkpoint of all ``steps``."""
    ckpt = run / CHECKPOINT
    if not ckpt.is_file():
        return False
    return int(read_checkpoint(ckpt)["step"]) >= steps


def train_stages(cfg: TrainConfig, resume: bool = True, progress: bool = True,
                 weights: str | None = None) -> TrainResult:
    """Train (or continue) both stages; returns the last stage's result.

    Raises:
        InputError: as :func:`~perception.model.train.train`.
    """
    first, second = stage_configs(cfg)
    if second is None:
        return train(first, resume=resume, progress=progress, weights=weights)
    if resume and finished(second.directory, second.steps):
        return TrainResult(second.directory, second.steps, [])
    if not (resume and finished(first.directory, first.steps)):
        train(first, resume=resume, progress=progress, weights=weights)
    return train(second, resume=resume, progress=progress, weights=str(first.directory / CHECKPOINT))


__all__ = ["STAGE1_DIR", "RelationStage", "finished", "stage_configs", "train_stages"]
