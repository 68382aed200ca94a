"""Two-stage training in one command: stage 1 in RUN/detector, the relation stage in RUN, each resumable."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

torch = pytest.importorskip("torch")

from perception.data.synthetic import CanopySpec, write_canopies  # noqa: E402
from perception.model.runs import profile_config  # noqa: E402
from perception.model.stages import STAGE1_DIR, finished, stage_configs, train_stages  # noqa: E402
from perception.model.train import CHECKPOINT, CONFIG, LOG, small_config  # noqa: E402


def config(data, out, steps, relation_stage):
    return small_config("tiny", str(data), steps=steps, min_size=96, max_size=128, out_dir=str(out),
                        train_split=None, batch_size=1, lr=0.02, warmup=0, checkpoint_every=2,
                        lr_steps=(1.0, 1.0), device="cpu", relation_stage=relation_stage)


def test_the_cpu_profile_has_a_relation_stage_and_a_second_stage_or_detector_only_run_has_none(tmp_path):
    cpu = replace(profile_config("cpu", "m", "d"), out_dir=str(tmp_path / "m"))
    first, second = stage_configs(cpu)
    assert second is not None and first.relation_stage == second.relation_stage == 0
    assert (first.steps, second.steps) == (1200, 400)
    assert first.directory == tmp_path / "m" / STAGE1_DIR and second.directory == tmp_path / "m"
    assert not first.freeze_detector and first.pair_label == "random" and first.relation_balance == 0
    assert second.freeze_detector and second.pair_label == "rarest" and second.relation_balance == 0.5
    assert stage_configs(replace(cpu, relations=False))[1] is None  # laboro-fruit: --detector-only
    assert stage_configs(replace(cpu, freeze_detector=True))[1] is None  # a second stage by hand
    assert stage_configs(replace(cpu, relation_stage=0))[1] is None


def test_both_stages_run_in_one_call_and_resume_stage_by_stage(tmp_path):
    torch.set_num_threads(1)
    write_canopies(tmp_path / "data", range(2), CanopySpec(width=128, height=96))
    run = tmp_path / "run"
    res = train_stages(config(tmp_path / "data", run, steps=2, relation_stage=2), progress=False)
    assert res.directory == run and res.step == 2 and len(res.losses) == 2
    assert finished(run / STAGE1_DIR, 2) and finished(run, 2)
    meta = json.loads((run / CONFIG).read_text())["train"]
    assert meta["freeze_detector"] and meta["pair_label"] == "rarest" and meta["steps"] == 2
    # the frozen detector is stage 1's, bit for bit
    stage1 = torch.load(run / STAGE1_DIR / CHECKPOINT, weights_only=False)["model"]
    stage2 = torch.load(run / CHECKPOINT, weights_only=False)["model"]
    det = [k for k in stage1 if k.startswith("detector.") and stage1[k].is_floating_point()]
    assert det and all(torch.equal(stage1[k], stage2[k]) for k in det)
    # done: nothing runs again
    again = train_stages(config(tmp_path / "data", run, steps=2, relation_stage=2), progress=False)
    assert again.losses == [] and len((run / LOG).read_text().splitlines()) == 2
    # a longer relation stage continues the second stage only
    more = train_stages(config(tmp_path / "data", run, steps=2, relation_stage=4), progress=False)
    assert len(more.losses) == 2 and len((run / STAGE1_DIR / LOG).read_text().splitlines()) == 2
