"""Observe and perceive one trial: build and render the simulated canopy, then turn the
observation into a scene graph (ground truth, the perception error model, or a trained model)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from agrilogic.eval.trial.observe_view import perceive_frame
from agrilogic.eval.trial.spec import TrialConfig, TrialSpec
from agrilogic.jsonio import JsonValue
from agrilogic.sim.bundle import SimScene, build_scene
from agrilogic.sim.canopy import UnplantableDraw, generate_canopy, get_scenario
from agrilogic.sim.placement import park_cart
from agrilogic.sim.robot_plan import Arms


# ---------------------------------------------------------------------------------------------
# Observation and perception
# ---------------------------------------------------------------------------------------------
def observe(spec: TrialSpec, cfg: TrialConfig, arms: Arms | None) -> SimScene:
    """The trial's live scene: the first canopy variant whose labels match the scenario and
    (with the robot) whose reference decision passes the motion gate. When the sheet's first
    candidate fails the gate at the default cart stop, the cart stops of
    agrilogic/sim/placement.py are tried first (kept: the first stop where that candidate
    passes); else the default stop is kept if a later candidate passes, and the canopy is
    re-drawn if none does. With ``cfg.cart == "push"`` a scene whose reference plan passes but whose
    push would start inside the leaf's box or is predicted not to clear (``reference_push_tier``
    1 or 2, agrilogic/sim/labels.py) tries the same stops and keeps the first whose plan passes
    with a better-ranked push, else the default stop. A variant whose row leaves no room for the scenario's planted
    situation (:class:`~agrilogic.sim.canopy.UnplantableDraw`) is re-drawn too, before it is
    rendered. ``labels["redraws"]`` counts the variants drawn before it,
    ``labels["placements_tried"]`` the cart stops tried over all variants, and
    ``labels["draws"]`` says for every variant drawn why it was not kept (:func:`why_not`,
    "" for the kept one) and lists the cart stops tried for it."""
    intended = get_scenario(spec.scenario).intended

    def build(variant: int, placement_m: tuple[float, float] = (0.0, 0.0)) -> SimScene:
        return build_scene(spec.seed, spec.scenario, cfg.width, cfg.height, variant,
                           arms=cfg.arms, robot=arms.mjcf if arms is not None else None,
                           gate=arms.gate if arms is not None else None, placement_m=placement_m)

    def matches(s: SimScene) -> bool:
        return (s.labels["task"], s.labels["cooperation"]) == intended

    def why(s: SimScene) -> str:
        return why_not(s.labels, intended)

    scene, infeasible, placements = None, 0, 0
    draws: list[dict[str, object]] = []
    for variant in range(max(1, cfg.max_variants)):
        unplantable = why_unplantable(spec, variant)
        if unplantable:
            draws.append({"variant": variant, "why": unplantable, "stops": []})
            continue
        if scene is not None:
            infeasible += scene.labels.get("reference_feasible") is False
            scene.close()
        scene = build(variant)
        kept = matches(scene) and scene.labels.get("reference_feasible") is not False
        draw: dict[str, object] = {"variant": variant, "why": why(scene), "stops": []}
        draws.append(draw)
        first_fails = scene.labels.get("reference_feasible") is False or \
            _count(scene.labels.get("candidates_tried", 1)) > 1
        tier = _push_tier(scene.labels)
        for_push = cfg.cart == "push" and not first_fails and tier is not None and tier > 0
        if matches(scene) and arms is not None and (first_fails or for_push):
            # the sheet's first candidate fails the gate here, or (--cart push) the reference's
            # push would start inside the leaf's box or is predicted not to clear: park the cart

            def at_stop(p: tuple[float, float], v: int = variant) -> SimScene:
                return build(v, p)

            def first_feasible(s: SimScene, worst: int | None = tier, for_push: bool = for_push) -> bool:
                ok = matches(s) and s.labels.get("reference_feasible") is True and \
                    _count(s.labels.get("candidates_tried", 0)) == 1
                better = _push_tier(s.labels)
                return ok and (not for_push or (better is not None and worst is not None and better < worst))

            def why_stop(s: SimScene, for_push: bool = for_push) -> str:
                return why(s) or (push_why(s.labels) if for_push else "")

            placed, stops = park_cart(scene, at_stop, first_feasible, arms.gate, why_stop)
            placements += len(stops)
            draw["stops"] = [stop.to_json() for stop in stops]
            if placed is not None:
                scene.close()
                scene, kept = placed, True
        if kept:
            draw["why"] = ""
            break
    if scene is None:
        raise UnplantableDraw(f"none of the {max(1, cfg.max_variants)} canopy variants leaves "
                              "room for the scenario's planted situation",
                              f"{spec.scenario} seed {spec.seed}")
    scene.labels["matches_scenario"] = matches(scene)
    scene.labels["redraws"] = int(scene.canopy.variant)
    scene.labels["redraws_infeasible"] = int(infeasible)
    scene.labels["placements_tried"] = int(placements)
    scene.labels["draws"] = draws
    return scene


def push_why(labels: Mapping[str, object]) -> str:
    """Why a cart stop whose reference plan passes the gate is not kept under ``--cart push``: its
    push (``reference_push_tier``, agrilogic/sim/labels.py) is no better than the default stop's."""
    tier = _push_tier(labels)
    if tier is None:
        return "no push in the reference plan here"
    return {0: "the push is no better here", 1: "the push would start inside the leaf's box"}.get(
        tier, "the push is predicted not to clear")


def _push_tier(labels: Mapping[str, object]) -> int | None:
    value = labels.get("reference_push_tier")
    return None if value is None else _count(value)


def why_unplantable(spec: TrialSpec, variant: int) -> str:
    """Why the canopy variant cannot be the trial's scene before it is rendered: "unplantable:
    ..." when its row leaves no room for the scenario's planted situation (the generator's
    :class:`~agrilogic.sim.canopy.UnplantableDraw`, a few draws in a thousand), else ""."""
    try:
        generate_canopy(spec.seed, spec.scenario, variant=variant)  # ~10 ms, no rendering
    except UnplantableDraw as exc:
        return f"unplantable: {exc.problem}"
    return ""


def why_not(labels: Mapping[str, object], intended: tuple[str, bool]) -> str:
    """Why a drawn canopy (or one cart stop of it) is not kept as the trial's scene, from its
    labels: another scenario than ``intended`` (task, cooperation), or the rule sheet's first
    candidate failing the motion gate (its violation codes); "" when it would be kept as
    drawn (its first candidate passes, or nothing was screened: no gate, no candidate)."""
    task, coop = str(labels["task"]), bool(labels["cooperation"])
    if (task, coop) != intended:
        return f"another scenario: {task}{' with' if coop else ' without'} cooperation"
    if labels.get("reference_feasible") is not False and _count(labels.get("candidates_tried", 0)) <= 1:
        return ""
    infeasible = labels.get("infeasible_candidates") or [[]]
    codes = [str(c) for c in _items(_items(infeasible)[0])]
    return "the first candidate fails the gate: " + (", ".join(codes) or "unknown")


def perceive(cfg: TrialConfig, spec: TrialSpec, sim: SimScene, image_path: Path | None
             ) -> dict[str, Any] | None:
    """The perception module's scene graph (None for ``gt``: the planner reads the ground truth).

    Objects are placed from the rendered depth image (box median), so the motion layer and
    the executor act on what was perceived, not on the truth.
    """
    # the trial's first frame; a later view (a look after a push, a second view) goes the same
    # way (agrilogic/eval/trial/observe_view.py)
    perceived = perceive_frame(cfg, spec.seed, sim.graph, sim.obs.depth_m, image_path)
    # a shallow copy of the same keys, in their order: the trial (run.py) still reads the scene by key
    return None if perceived is None else dict(perceived)




def _count(value: object) -> int:
    """A count among a scene's labels (an int; ``int`` of anything else, as the labels were read before)."""
    if isinstance(value, bool | int | float | str):
        return int(value)
    raise TypeError(f"a label count must be a number, got {type(value).__name__}")


def _items(value: object) -> list[JsonValue]:
    """A list among a scene's labels (``infeasible_candidates``: the violation codes of each candidate)."""
    if isinstance(value, list | tuple):
        return list(value)
    raise TypeError(f"a label list must be a list, got {type(value).__name__}")
