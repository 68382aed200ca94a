"""What a campaign is: its trials, planners and options, the trial plan drawn from the mix, and
the check that a resumed run keeps the options that define its trials.

The trials come from the ground-truth mix (``--mix paper``: the paper's 11 H / 14 P / 25 T,
14 cooperative), shuffled by the campaign seed; trial k has seed ``seed * 100000 + k`` and pair
id ``t%04d``. ``campaign.json`` holds the options that define the trials; what a resumed run
must agree with is :mod:`agrilogic.eval.campaign.resume`. Unusable options are refused before
anything starts (:func:`check_campaign`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import TypedDict

from agrilogic.confidence import check_modes
from agrilogic.errors import InputError
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig, TrialSpec, parse_perception, resolve_checkpoint
from agrilogic.jsonio import JsonObject
from agrilogic.planners.base import PLANNER_NAMES
from agrilogic.planners.llm import LLMOptions
from agrilogic.sim.canopy import scenario_mix
from agrilogic.sim.render import check_resolution

CONFIG_NAME = "campaign.json"
CAMPAIGN_VERSION = 1
#: Seeds of consecutive trials: seed * SEED_STRIDE + index.
SEED_STRIDE = 100_000


class DefiningJson(TypedDict):
    """The options that decide what a campaign's trials are (``campaign.json``; a resume must match them)."""

    seed: int
    trial: JsonObject


@dataclass(frozen=True)
class Campaign:
    """What to run: ``trials`` trials under ``trial`` options, each with every planner."""

    trials: int | None
    planners: tuple[PlannerSpec, ...]
    trial: TrialConfig = field(default_factory=TrialConfig)
    seed: int = 0

    def __post_init__(self) -> None:
        if self.trials is not None and self.trials < 0:
            raise InputError("--trials", f"must be >= 0, got {self.trials}")
        if self.seed < 0:
            raise InputError("--seed", f"must be >= 0, got {self.seed}")
        if not self.planners:
            raise InputError("--planner", "give at least one planner")
        labels = [p.label for p in self.planners]
        if len(set(labels)) != len(labels):
            raise InputError("--planner", f"the same planner twice: {', '.join(labels)}")

    def defining(self) -> DefiningJson:
        """The options that decide what the trials are (must match when resuming)."""
        return {"seed": self.seed, "trial": self.trial.to_json()}


def mix_counts(mix: str | None) -> str | dict[str, int]:
    """``paper`` or ``NAME=COUNT,...`` (``NAME:COUNT`` also accepted) -> the scenario mix."""
    if mix is None or mix == "paper":
        return "paper"
    counts: dict[str, int] = {}
    for item in filter(None, (s.strip() for s in mix.split(","))):
        sep = "=" if "=" in item else ":"
        name, _, num = item.partition(sep)
        if not num.strip().isdigit():
            raise InputError("--mix", f"expected NAME=COUNT, got {item!r}")
        counts[name.strip()] = counts.get(name.strip(), 0) + int(num)
    if not counts:
        raise InputError("--mix", "empty mix")
    return counts


def trial_seed(seed: int, index: int) -> int:
    return seed * SEED_STRIDE + index


def plan_trials(n: int | None, mix: str | None, seed: int) -> list[TrialSpec]:
    """The campaign's trials: the mix shuffled by ``seed``, repeated (reshuffled) to fill ``n``.

    ``n`` None = one pass over the mix (50 for ``paper``).
    """
    counts = mix_counts(mix)
    rounds: list[str] = []
    r = 0
    first = list(scenario_mix(counts, seed))
    if not first:
        raise InputError("--mix", "the mix has no trials")
    total = len(first) if n is None else n
    if total > SEED_STRIDE:
        raise InputError("--trials", f"at most {SEED_STRIDE} trials per campaign seed")
    while len(rounds) < total:
        rounds.extend(first if r == 0 else scenario_mix(counts, seed + r * 7919))
        r += 1
    return [TrialSpec(k, f"t{k:04d}", trial_seed(seed, k), rounds[k]) for k in range(total)]


def check_campaign(campaign: Campaign) -> None:
    """Refuse unusable options before anything starts (one-line errors)."""
    kind, arg, _ = parse_perception(campaign.trial.perception)
    if kind == "sgg":
        resolve_checkpoint(str(arg))
    if campaign.trial.arms not in ("robot", "proxy"):
        raise InputError("--arms", f"expected robot or proxy, got {campaign.trial.arms!r}")
    check_resolution(campaign.trial.width, campaign.trial.height)
    check_modes(campaign.trial.confidence, (p.name for p in campaign.planners))
    for p in campaign.planners:
        if p.name not in PLANNER_NAMES:
            raise InputError("--planner", f"unknown planner {p.name!r} (expected rules, asp or llm)")
        if p.name == "llm":
            opts = {k: v for k, v in p.llm.items() if k in {f.name for f in dataclasses.fields(LLMOptions)}}
            LLMOptions(**{**opts, "decoding": p.decoding or "free"})
