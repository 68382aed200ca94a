"""A short training run on drawn canopies: loss goes down, runs resume, seeds repeat, config is written."""

from __future__ import annotations

import json

import pytest

torch = pytest.importorskip("torch")

from perception.data.scenes import load_samples  # noqa: E402
from perception.data.synthetic import CanopySpec, write_canopies  # noqa: E402
from perception.graph import default_vocab  # noqa: E402
from perception.model.freq_bias import frequency_bias  # noqa: E402
from perception.model.predict import load_model  # noqa: E402
from perception.model.sgg import SceneGraphModel  # noqa: E402
from perception.model.tensors import sample_tensors  # noqa: E402
from perception.model.train import CONFIG, LOG, TrainConfig, seed_everything, small_config, train  # noqa: E402

SPEC = CanopySpec(width=128, height=96)


def config(data, out, steps):
    return small_config("tiny", str(data), steps=steps, min_size=96, max_size=128, out_dir=str(out),
                        train_split=None, batch_size=1, lr=0.02, warmup=0, checkpoint_every=3,
                        lr_steps=(1.0, 1.0), device="cpu")


def eval_loss(model, batch) -> float:
    seed_everything(123)
    model.train()
    with torch.no_grad():
        parts = model.losses([b[0] for b in batch], [b[1] for b in batch])
    return float(sum(parts.values()))


def test_training_lowers_the_loss_and_resumes(tmp_path):
    torch.set_num_threads(1)
    write_canopies(tmp_path / "data", range(2), SPEC)
    out = tmp_path / "run"
    first = train(config(tmp_path / "data", out, steps=3), progress=False)
    assert first.step == 3 and len(first.losses) == 3
    meta = json.loads((out / CONFIG).read_text())
    assert meta["train"]["model"]["detector"]["backbone"] == "mobilenet_v3"
    assert meta["train"]["model"]["relations"] is True
    assert TrainConfig.from_json(meta["train"]).steps == 3
    resumed = train(config(tmp_path / "data", out, steps=9), progress=False)
    assert resumed.step == 9 and len(resumed.losses) == 6  # steps 4..9 only
    assert len((out / LOG).read_text().splitlines()) == 9

    samples = load_samples(tmp_path / "data")
    batch = [sample_tensors(s) for s in samples]
    vocab = default_vocab()
    cfg = config(tmp_path / "data", out, steps=9)
    seed_everything(cfg.seed)
    bias = frequency_bias([b[2] for b in batch], len(vocab.classes), len(vocab.predicates))
    initial = SceneGraphModel(cfg.model, bias)
    trained, _ = load_model(out)
    before, after = eval_loss(initial, batch), eval_loss(trained, batch)
    assert after < 0.9 * before, (before, after)

    again = train(config(tmp_path / "data", tmp_path / "again", steps=2), progress=False)
    assert again.losses == pytest.approx(first.losses[:2], rel=1e-5)  # same seeds, same run
