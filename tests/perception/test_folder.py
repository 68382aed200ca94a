"""Opening a model folder: a checkpoint that would run code, an unverified, damaged or foreign folder, each
one line (exit 2); a sealed folder loads."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

torch = pytest.importorskip("torch")

from agrilogic.cli.exit_codes import run_command  # noqa: E402
from agrilogic.errors import InputError  # noqa: E402
from perception.digest import DIGEST, write_digest  # noqa: E402
from perception.model.folder import model_config, open_model_folder  # noqa: E402
from perception.model.predict import load_model  # noqa: E402
from perception.model.sgg import SceneGraphModel  # noqa: E402
from perception.model.train import small_config  # noqa: E402


@pytest.fixture(scope="module")
def sealed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A small model folder as training leaves it: config.json, checkpoint.pt, digest.json."""
    torch.manual_seed(0)
    folder = tmp_path_factory.mktemp("model") / "run"
    folder.mkdir()
    cfg = small_config("f", "data", steps=1, min_size=96, max_size=128)
    model = SceneGraphModel(cfg.model)
    (folder / "config.json").write_text(json.dumps({"train": cfg.to_json()}), encoding="utf-8")
    torch.save({"model": model.state_dict(), "step": 1}, folder / "checkpoint.pt")
    write_digest(folder)
    return folder


def _copy(sealed: Path, tmp_path: Path) -> Path:
    out = tmp_path / "m"
    shutil.copytree(sealed, out)
    return out


class _RunsCode:
    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple[object, tuple[str, str]]:
        return (open, (str(self.marker), "w"))


def _fails_in_one_line(folder: Path, match: str) -> str:
    with pytest.raises(InputError, match=match) as exc:
        load_model(folder)
    line = exc.value.one_line()
    assert "\n" not in line and len(line) < 500
    assert run_command(lambda: load_model(folder) and 0) == 2  # the CLI's exit code: 2, never 3
    return line


def test_a_sealed_folder_loads_and_predicts(sealed: Path) -> None:
    model, meta = load_model(sealed)
    assert meta["train"]["name"] == "f"
    out = model.predict([torch.rand(3, 96, 128)], "sgdet")[0]
    assert out["boxes"].shape[1] == 4


def test_a_checkpoint_that_would_run_code_is_refused_and_runs_nothing(sealed: Path, tmp_path: Path) -> None:
    folder = _copy(sealed, tmp_path)
    marker = tmp_path / "ran"
    state = torch.load(folder / "checkpoint.pt", weights_only=True)
    torch.save({**state, "hook": _RunsCode(marker)}, folder / "checkpoint.pt")
    write_digest(folder)  # whoever can write the folder can write its digest: the loading must hold alone
    _fails_in_one_line(folder, "refused: loading it could run code")
    assert not marker.exists()


def test_a_folder_without_a_digest_is_refused(sealed: Path, tmp_path: Path) -> None:
    folder = _copy(sealed, tmp_path)
    (folder / DIGEST).unlink()
    _fails_in_one_line(folder, "no digest.json")


@pytest.mark.parametrize("name", ["checkpoint.pt", "config.json"])
def test_a_flipped_byte_in_the_weights_or_the_configuration_is_refused(sealed: Path, tmp_path: Path,
                                                                       name: str) -> None:
    folder = _copy(sealed, tmp_path)
    data = bytearray((folder / name).read_bytes())
    data[len(data) // 2] ^= 0x01
    (folder / name).write_bytes(bytes(data))
    _fails_in_one_line(folder, f"{name}: sha256 .* differs from the recorded")


@pytest.mark.parametrize(("text", "match"), [
    ("{\"nothing\": 1}", "no 'train'"),
    ("not json at all", "not a JSON configuration"),
    ("{\"train\": {\"model\": {\"detector\": {\"backbone\": \"mobilenet_v3\"", "not a JSON configuration"),
    ("[]", "no 'train'"),
    ("{\"train\": {\"model\": {\"detector\": {\"backbone\": \"vgg16\"}}}}", "unknown backbone"),
    ("{\"train\": {\"model\": {\"max_objects\": \"many\"}}}", "max_objects"),
    ("{\"train\": {\"model\": {\"motifs\": {\"hidden\": 100000000}}}}", "hidden"),
    ("{\"train\": {\"model\": {\"colours\": 3}}}", "unknown setting"),
])
def test_a_damaged_configuration_is_one_line(sealed: Path, tmp_path: Path, text: str, match: str) -> None:
    folder = _copy(sealed, tmp_path)
    (folder / "config.json").write_text(text, encoding="utf-8")
    write_digest(folder)
    _fails_in_one_line(folder, match)


def test_weights_of_another_backbone_or_a_truncated_checkpoint_are_one_line(sealed: Path, tmp_path: Path) -> None:
    folder = _copy(sealed, tmp_path)
    meta = json.loads((folder / "config.json").read_text())
    meta["train"]["model"]["detector"]["backbone"] = "resnet50"
    (folder / "config.json").write_text(json.dumps(meta))
    write_digest(folder)
    _fails_in_one_line(folder, "do not fit the configured model")
    folder = _copy(sealed, tmp_path / "b")
    data = (folder / "checkpoint.pt").read_bytes()
    (folder / "checkpoint.pt").write_bytes(data[: len(data) // 3])
    write_digest(folder)
    _fails_in_one_line(folder, "not a readable torch file")
    torch.save({"model": {"unrelated": torch.zeros(2)}}, folder / "checkpoint.pt")
    write_digest(folder)
    _fails_in_one_line(folder, "do not fit the configured model")
    torch.save([1, 2, 3], folder / "checkpoint.pt")
    write_digest(folder)
    _fails_in_one_line(folder, "not a model checkpoint")


def test_open_model_folder_builds_no_network_and_checks_every_setting(sealed: Path) -> None:
    opened = open_model_folder(sealed / "checkpoint.pt")  # the folder, or its checkpoint.pt
    assert opened.folder == sealed and opened.state is not None
    assert opened.config.detector.backbone == "mobilenet_v3"
    for bad in ({"train": {"model": {"relations": "yes"}}}, {"train": {"model": {"detector": []}}},
                {"train": {"model": {"detector": {"score_thresh": float("nan")}}}},
                {"train": {"model": {"max_pairs": True}}}, {"train": "x"}, None):
        with pytest.raises(InputError):
            model_config(bad, "config.json")
