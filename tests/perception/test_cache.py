"""The frozen-trunk cache: mirrored images, batching, and a short fine-tune on simulated scenes."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("efficientnet_lite_pytorch")
pytest.importorskip("mujoco")

from perception.data.scenes import load_samples  # noqa: E402
from perception.graph import default_vocab  # noqa: E402
from perception.model.cache import build_cache, collate, mirror  # noqa: E402
from perception.model.freq_bias import frequency_bias  # noqa: E402
from perception.model.predict import load_model  # noqa: E402
from perception.model.sgg import SceneGraphModel  # noqa: E402
from perception.model.tensors import sample_tensors  # noqa: E402
from perception.model.train import seed_everything, small_config, train  # noqa: E402


def test_mirror_flips_the_boxes_with_the_image() -> None:
    image = torch.zeros(3, 4, 10)
    image[:, :, 0] = 1.0
    flipped, t = mirror(image, {"boxes": torch.tensor([[1.0, 0.0, 3.0, 2.0]]), "labels": torch.tensor([1])})
    assert flipped[0, 0, 9] == 1.0 and flipped[0, 0, 0] == 0.0
    assert t["boxes"].tolist() == [[7.0, 0.0, 9.0, 2.0]] and t["labels"].tolist() == [1]


@pytest.fixture(scope="module")
def sim_scenes(tmp_path_factory: pytest.TempPathFactory) -> Path:
    import os

    os.environ.setdefault("MUJOCO_GL", "egl")
    from agrilogic.sim.bundle import generate_scene, write_bundle

    root = tmp_path_factory.mktemp("sim")
    for seed, scenario in ((910001, "ripe_leaf_occluded"), (910002, "dense_unripe")):
        scene = generate_scene(seed, scenario, 320, 180)
        try:
            write_bundle(scene, root / f"s{seed}")
        finally:
            scene.close()
    return root


def _config(data: Path, out: Path, steps: int):  # type: ignore[no-untyped-def]
    cfg = small_config("eff", str(data), steps=steps, backbone="efficientnet_lite0", min_size=96, max_size=160,
                       out_dir=str(out), train_split=None, batch_size=2, lr=0.02, warmup=0, checkpoint_every=4,
                       lr_steps=(1.0, 1.0), device="cpu")
    return replace(cfg, model=replace(cfg.model, detector=replace(cfg.model.detector, fpn_channels=32)))


def _eval_loss(model: SceneGraphModel, batch: list) -> float:  # type: ignore[type-arg]
    seed_everything(123)
    model.train()
    with torch.no_grad():
        parts = model.losses([b[0] for b in batch], [b[1] for b in batch])
    return float(sum(parts.values()))


def test_cache_batches_and_a_short_fine_tune_lowers_the_loss(sim_scenes: Path, tmp_path: Path) -> None:
    torch.set_num_threads(1)
    samples = load_samples(sim_scenes)
    batch = [sample_tensors(s) for s in samples]
    vocab = default_vocab()
    cfg = _config(sim_scenes, tmp_path / "run", steps=4)
    seed_everything(cfg.seed)
    bias = frequency_bias([b[2] for b in batch], len(vocab.classes), len(vocab.predicates))
    initial = SceneGraphModel(cfg.model, bias)
    cache = build_cache(initial, [(b[0], b[1]) for b in batch], progress=False)
    assert len(cache) == 2 * len(batch)  # each image and its mirror
    assert all(v.dtype == torch.float16 for c in cache for v in c.frozen.values())
    cached, images, targets_t, targets = collate(cache[:3], torch.device("cpu"))
    assert images.tensors.shape[0] == 3 and cached["0"].shape[0] == 3
    assert len(targets_t) == len(targets) == 3

    first = train(cfg, progress=False)
    resumed = train(_config(sim_scenes, tmp_path / "run", steps=12), progress=False)
    assert (first.step, resumed.step, len(resumed.losses)) == (4, 12, 8)  # resumed after step 4
    trained, _ = load_model(tmp_path / "run")
    before, after = _eval_loss(initial, batch), _eval_loss(trained, batch)
    assert after < 0.9 * before, (before, after)
