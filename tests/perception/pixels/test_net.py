"""perception/pixels/net.py: the pixel classifier's inputs, training, file and bad model files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agrilogic.errors import InputError

torch = pytest.importorskip("torch")

from perception.pixels import net  # noqa: E402

H, W = 40, 60


def _frame(seed: int = 0) -> net.Frame:
    """Random colour and depth; the right half is 'fruit (red)' where it is red, the rest background."""
    rng = np.random.default_rng(seed)
    rgb = rng.integers(0, 60, (H, W, 3), dtype=np.uint8)
    rgb[:, W // 2:, 0] = 220
    classes = np.zeros((H, W), dtype=np.uint8)
    classes[:, W // 2:] = net.CLASSES.index("red")
    return net.Frame(rgb, np.full((H, W), 0.5, dtype=np.float32), classes, 400.0)


def test_a_flat_depth_has_no_slope_and_invalid_depth_is_marked() -> None:
    rgb = np.full((H, W, 3), 128, dtype=np.uint8)
    depth = np.full((H, W), 0.5)
    depth[:, :20] = 0.0
    x = net.features(rgb, depth, 400.0).numpy()
    assert np.allclose(x[3:5, :, 22:-1], 0.0) and x[5, 0, 0] == 0.0 and x[5, 0, 50] == 1.0
    assert np.allclose(x[:3], 128 / 255.0)


def test_features_and_probabilities_have_the_frame_s_size() -> None:
    f = _frame()
    assert tuple(net.features(f.rgb, f.depth_m, f.fx_px).shape) == (6, H, W)
    probs = net.class_probs(net.network().eval(), f.rgb, f.depth_m, f.fx_px)
    assert probs.shape == (len(net.CLASSES), H, W) and np.allclose(probs.sum(axis=0), 1.0, atol=1e-5)
    with pytest.raises(InputError, match="must be aligned"):
        net.class_probs(net.network().eval(), f.rgb, f.depth_m[:, :-1], f.fx_px)


def test_training_learns_a_separable_class_and_the_file_round_trips(tmp_path: Path) -> None:
    torch.set_num_threads(1)
    model = net.train([_frame(0), _frame(1)], steps=40, seed=0, crop=32, batch=4)
    f = _frame(2)
    labels = net.class_probs(model, f.rgb, f.depth_m, f.fx_px).argmax(axis=0)
    assert (labels[:, W // 2 + 3:] == net.CLASSES.index("red")).mean() > 0.9  # the red half is fruit
    assert (labels[:, :W // 2 - 3] == 0).mean() > 0.9  # the rest background
    path = tmp_path / "pixels.pt"
    net.save(model, path)
    again = net.load(path)
    assert np.allclose(net.class_probs(again, f.rgb, f.depth_m, f.fx_px),
                       net.class_probs(model, f.rgb, f.depth_m, f.fx_px), atol=1e-6)


def test_no_frames_is_one_error() -> None:
    with pytest.raises(InputError, match="no labelled frames"):
        net.train([], steps=1)


def test_a_bad_model_file_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no such pixel model file"):
        net.load(tmp_path / "none.pt")
    text = tmp_path / "text.pt"
    text.write_text("not a model")
    with pytest.raises(InputError, match="not a pixel model file"):
        net.load(text)
    other = tmp_path / "other.pt"
    torch.save({"weight": torch.zeros(3)}, other)
    with pytest.raises(InputError, match="other weights"):
        net.load(other)
    state = net.network().state_dict()
    state["0.weight"] = torch.full_like(state["0.weight"], float("nan"))
    torch.save(state, tmp_path / "nan.pt")
    with pytest.raises(InputError, match="finite tensor"):
        net.load(tmp_path / "nan.pt")
    big = tmp_path / "big.pt"
    big.write_bytes(b"\0" * (net.MAX_MODEL_BYTES + 1))
    with pytest.raises(InputError, match="is not a pixel model"):
        net.load(big)
