"""scripts/demo.sh (issue #29, item 5): one sentence per step, the expected failures say so, and the
script exits 1 when a step's exit code differs from the expected one. Run against a stand-in CLI
(``AGRILOGIC``) that answers every command with exit 0, so no step needs the real pipeline."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _demo(tmp_path: Path, fake_exit: int) -> subprocess.CompletedProcess[str]:
    fake = tmp_path / "agrilogic"
    fake.write_text(f"#!/bin/sh\n[ \"$1\" = --help ] && exit 0\n[ \"$2\" = --help ] && exit 0\nexit {fake_exit}\n")
    fake.chmod(0o755)
    env = {**os.environ, "AGRILOGIC": str(fake), "DEMO_OUT": str(tmp_path / "out")}
    return subprocess.run(["bash", str(ROOT / "scripts" / "demo.sh")], env=env, capture_output=True, text=True,
                          timeout=120, check=False)


def test_each_step_is_narrated_and_an_unexpected_exit_code_fails_the_demo(tmp_path: Path) -> None:
    run = _demo(tmp_path, 0)
    assert run.returncode == 1, run.stdout + run.stderr
    out = run.stdout
    assert "[1] The scene graph becomes the closed FACT set" in out
    assert "(expected to fail: exit 1)" in out  # the hallucinated plan's check
    assert "(exit 0, as expected)" in out and "(exit 0, EXPECTED 1)" in out
    assert "demo: 2 of 6 steps ended with an unexpected exit code:" in out
    assert "check examples/fig4_leaf_occlusion.json examples/fig4_hallucinated.plan.json -> exit 0, expected 1" in out


def test_the_steps_expected_to_succeed_are_checked_too(tmp_path: Path) -> None:
    run = _demo(tmp_path, 1)  # every step now exits 1: the four steps expected to succeed are the wrong ones
    assert run.returncode == 1
    assert "demo: 4 of 6 steps ended with an unexpected exit code:" in run.stdout
