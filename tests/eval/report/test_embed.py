"""report.html embeds only image files inside the run, of a bounded size; anything else is a
reason on the page and the report goes on."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest

from agrilogic.cli import main
from agrilogic.eval.report.embed import MAX_IMAGE_BYTES, image_to_embed, run_root

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "run"
PNG = b"\x89PNG\r\n\x1a\n" + b"\0" * 64


@pytest.fixture()
def run(tmp_path: Path) -> Path:
    root = tmp_path / "run"
    (root / "trials").mkdir(parents=True)
    (root / "campaign.json").write_text("{}")
    (root / "trials" / "a.png").write_bytes(PNG)
    return root


def test_an_image_inside_the_run_is_embedded(run: Path) -> None:
    found = image_to_embed("trials/a.png", run)
    assert found.data == PNG and found.mime == "image/png" and not found.reason
    (run / "trials" / "b.jpg").write_bytes(b"\xff\xd8\xff\xe0" + b"\0" * 16)
    assert image_to_embed("trials/b.jpg", run).mime == "image/jpeg"


def test_a_planner_view_reaches_the_runs_images(run: Path) -> None:
    view = run / "planners" / "rules"
    view.mkdir(parents=True)
    assert run_root(view) == run
    assert image_to_embed("../../trials/a.png", view).data == PNG


@pytest.mark.parametrize(("name", "reason"), [
    ("../secret.png", "outside the run directory"),
    ("ABSOLUTE", "outside the run directory"),
    ("trials/missing.png", "cannot be read"),
    ("trials/text.png", "not a PNG or JPEG image"),
    ("trials", "not a regular file"),
    ("trials/link.png", "outside the run directory"),
    ("", "not a file name"),
])
def test_what_is_not_embedded_says_why(run: Path, name: str, reason: str) -> None:
    secret = run.parent / "secret.png"
    secret.write_bytes(PNG)  # a real image, but not the run's
    (run / "trials" / "text.png").write_text("root:x:0:0:root:/root:/bin/bash\n")
    (run / "trials" / "link.png").symlink_to(secret)
    found = image_to_embed(str(secret) if name == "ABSOLUTE" else name, run)
    assert found.data is None and reason in found.reason


def test_a_huge_file_is_refused_before_it_is_read(run: Path) -> None:
    big = run / "trials" / "big.png"
    with open(big, "wb") as fh:  # sparse: 1.5 GB that takes no disk
        fh.write(PNG)
        fh.truncate(1_500_000_000)
    found = image_to_embed("trials/big.png", run)
    assert found.data is None and f"larger than {MAX_IMAGE_BYTES // 2**20} MiB" in found.reason


def test_a_fifo_does_not_block_the_report(run: Path) -> None:
    os.mkfifo(run / "trials" / "pipe.png")
    assert "not a regular file" in image_to_embed("trials/pipe.png", run).reason


def test_the_report_shows_the_reason_and_goes_on(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = tmp_path / "run"
    shutil.copytree(FIXTURE, run)
    lines = (run / "trials.jsonl").read_text().splitlines()
    raw = [json.loads(line) for line in lines]
    (tmp_path / "passwd.png").write_text("root:x:0:0:SECRET-TEXT\n")
    raw[1]["scene"]["image"] = str(tmp_path / "passwd.png")
    raw[2]["scene"]["image"] = "../passwd.png"
    (run / "trials.jsonl").write_text("".join(json.dumps(r) + "\n" for r in raw))
    assert main(["report", str(run), "--no-plots"]) == 0
    html = (run / "report" / "report.html").read_text()
    assert html.count("image not embedded: outside the run directory") == 2
    assert "SECRET-TEXT" not in html and "cm9vdDp4OjA6MDpTRUNSRVQtVEVYVA" not in html  # nor as base64
    assert "data:image/png;base64" in html  # the first trial's own image still is
