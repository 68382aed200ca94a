"""One closed-loop trial (Section 4.1): observe -> perception -> FACTs -> plan -> verify/repair
-> feasibility -> execute or abort -> one record per planner.

:func:`run_trial` is what every executor runs (in this process, in a worker process or on a
Ray worker). It builds the simulated scene once and runs every requested planner on the same
observation and the same admitted FACTs (paired comparison), resetting the simulation between
executions. Each planner gives one JSON record in the shape of
``agrilogic/schemas/trial.schema.json``; nothing is written here (the campaign writes).

Deterministic per trial seed: the canopy, the perception noise, the language model's sampling
(the KV cache is cleared before each decision), the motion gate's restarts and the simulation
all draw from :attr:`TrialSpec.seed`. Only the fields in :data:`TIMING_KEYS` (wall times,
memory) differ between two runs of the same trial.

Definitions used for the Table 4 flags (documented in docs/evaluation.md): the *final
candidate* is the accepted plan, or else the last attempt's candidate. PSR = it passed the plan
schema and no ``precondition`` check failed; CAS = schema and no ``sequence`` check failed;
FnE = schema and no ``feasibility`` check failed (the motion gate with ``--arms robot``, the
proxy's reach and well-formedness check with ``--arms proxy``; a candidate the logic gate
rejected is screened too, so FnE is a measurement, not "nobody looked"); HR = any attempt
cited a non-FACT.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import resource
import sys
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agrilogic.errors import AgrilogicError, InputError
from agrilogic.violation import Violation

SCHEMA_VERSION = 1
#: Where each trial's observation is written, relative to the run directory.
TRIALS_DIR = "trials"
#: K_rel used for ground-truth graphs: they score every relation 1.0 and often carry more
#: than 100 relations, so the paper's K_rel = 100 would cut true relations at random.
GT_K_REL = 1_000_000
#: Record keys that hold wall-clock time or memory (everything else is deterministic).
TIMING_KEYS = frozenset({"timing", "latency_s", "generation_s", "verification_s", "screening_ms",
                         "solve_s", "total_ms", "timings_ms", "wall_s"})
PLANNER_NAMES = ("rules", "asp", "llm")


# ---------------------------------------------------------------------------------------------
# What a trial is
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PlannerSpec:
    """One planner configuration of a campaign: ``label`` names it in trial ids and reports."""

    name: str  # rules | asp | llm
    decoding: str | None = None  # llm only
    llm: Mapping[str, Any] = field(default_factory=dict)  # LLMOptions fields (llm only)

    @property
    def label(self) -> str:
        return self.name if self.name != "llm" else f"llm-{self.decoding or 'free'}"

    def to_json(self) -> dict[str, Any]:
        return {"planner": self.name, "label": self.label, "decoding": self.decoding,
                "llm": dict(self.llm) if self.name == "llm" else None}


@dataclass(frozen=True)
class TrialConfig:
    """Everything about the trials that does not change from one trial to the next."""

    perception: str = "gt"  # gt | noise:PRESET[@SCALE] | sgg:CHECKPOINT
    mix: str | None = "paper"
    width: int = 320
    height: int = 180
    arms: str = "robot"  # robot | proxy
    robot: str | None = None
    execute: bool = True
    tau_det: float = 0.05
    k_rel: int | None = None  # None: GT_K_REL for gt, 100 (Table 1) otherwise
    constants: tuple[str, ...] = ()
    rules: tuple[str, ...] = ()
    max_variants: int = 16
    confidence: str = "off"  # off | reobserve | conservative (agrilogic.eval.trial_confidence)

    @property
    def gates(self) -> dict[str, Any]:
        return {"tau_det": self.tau_det, "k_rel": self.effective_k_rel}

    @property
    def effective_k_rel(self) -> int:
        if self.k_rel is not None:
            return self.k_rel
        return GT_K_REL if self.perception == "gt" else 100

    def to_json(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        out["constants"], out["rules"] = list(self.constants), list(self.rules)
        out["gates"] = self.gates
        return out


@dataclass(frozen=True)
class TrialSpec:
    """One trial: its index in the campaign, pair id (shared by every planner), seed, scenario."""

    index: int
    pair_id: str
    seed: int
    scenario: str


def trial_id(pair_id: str, label: str) -> str:
    """The record's unique id: the trial's pair id and the planner label."""
    return f"{pair_id}-{label}"


def parse_perception(spec: str) -> tuple[str, str | None, float]:
    """``gt`` | ``noise:PRESET[@SCALE]`` | ``sgg:CHECKPOINT`` -> (kind, argument, relation scale).

    Raises:
        InputError: an unknown kind, preset or a bad scale.
    """
    kind, _, arg = spec.partition(":")
    if kind == "gt" and not arg:
        return "gt", None, 1.0
    if kind == "noise" and arg:
        name, _, scale = arg.partition("@")
        from perception.errors import PRESETS

        if name not in PRESETS:
            raise InputError("--perception", f"unknown noise preset {name!r} (expected one of: "
                             f"{', '.join(PRESETS)})")
        try:
            q = float(scale) if scale else 1.0
        except ValueError:
            raise InputError("--perception", f"relation scale must be a number, got {scale!r}") from None
        if not (math.isfinite(q) and q >= 0):
            raise InputError("--perception", f"relation scale must be >= 0, got {scale!r}")
        return "noise", name, q
    if kind == "sgg" and arg:
        return "sgg", arg, 1.0
    raise InputError("--perception", f"expected gt, noise:PRESET[@SCALE] or sgg:CHECKPOINT, got {spec!r}")


def resolve_checkpoint(spec: str) -> Path:
    """The model folder of ``sgg:CHECKPOINT`` (a path, or a run name under the model cache).

    Raises:
        InputError: one line, when there is no such model folder or it has no checkpoint.
    """
    p = Path(spec).expanduser()
    if not p.exists():
        # perception.model.train.default_dir, without importing torch here
        d = Path(os.environ.get("AGRILOGIC_CACHE", "~/.cache/agrilogic")).expanduser() / "models" / spec
        if not d.exists():
            raise InputError(f"sgg:{spec}", f"no model folder here nor at {d} (train one with "
                             f"'agrilogic sgg train', or use --perception gt / noise:PRESET)")
        p = d
    folder = p if p.is_dir() else p.parent
    if not (folder / "config.json").is_file():
        raise InputError(f"sgg:{spec}", "not a model folder (no config.json); train one with "
                         "'agrilogic sgg train'")
    if p.is_dir() and not (folder / "checkpoint.pt").is_file():
        raise InputError(f"sgg:{spec}", "the model folder has no checkpoint.pt (training not finished?)")
    return p


# ---------------------------------------------------------------------------------------------
# Per-process caches: robot model, rules, language model, scene-graph model
# ---------------------------------------------------------------------------------------------
_CACHE: dict[Any, Any] = {}


def _cached(key: Any, make: Callable[[], Any]) -> Any:
    if key not in _CACHE:
        _CACHE[key] = make()
    return _CACHE[key]


def clear_caches() -> None:
    """Forget the loaded models (tests; a worker keeps them for its whole life)."""
    _CACHE.clear()


def _arms(robot: str | None) -> Any:
    from agrilogic.sim.robot_exec import load_arms

    return _cached(("arms", robot), lambda: load_arms(robot, 0))


def _rules(cfg: TrialConfig) -> Any:
    from agrilogic.rules import RuleSet
    from agrilogic.verify import Verifier

    def make() -> Any:
        rules = RuleSet.load(list(cfg.rules), list(cfg.constants))
        return rules, Verifier(rules)

    return _cached(("rules", cfg.rules, cfg.constants), make)


def _llm_backend(options: Mapping[str, Any]) -> Any:
    from agrilogic.planners.llm import LLMOptions, make_backend

    fields = {k: options[k] for k in ("model_path", "url", "http_model", "timeout_s", "n_ctx", "n_threads")
              if k in options}
    key = ("llm", tuple(sorted(fields.items())))
    return _cached(key, lambda: make_backend(LLMOptions(**fields)))


def _predictor(checkpoint: str, gates: Mapping[str, Any]) -> Any:
    def make() -> Any:
        from agrilogic.gates import GateConfig
        from perception.model.predict import Predictor, load_model

        path = resolve_checkpoint(checkpoint)
        model, _ = load_model(path)
        return Predictor(model, GateConfig(gates["tau_det"], gates["k_rel"]), name=path.name)

    return _cached(("sgg", checkpoint, tuple(sorted(gates.items()))), make)


# ---------------------------------------------------------------------------------------------
# Timing and memory
# ---------------------------------------------------------------------------------------------
def _peak_rss_bytes() -> int:
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(peak if sys.platform == "darwin" else peak * 1024)


def _rss_bytes() -> int | None:
    try:
        with open("/proc/self/statm", encoding="ascii") as fh:
            return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return None


class Modules:
    """Per-module latency [s], calls and the process's memory high-water mark after it [bytes]."""

    def __init__(self) -> None:
        self.modules: dict[str, dict[str, Any]] = {}

    def add(self, name: str, seconds: float, calls: int = 1) -> None:
        m = self.modules.setdefault(name, {"latency_s": 0.0, "calls": 0, "peak_memory_bytes": None})
        m["latency_s"] = round(m["latency_s"] + max(0.0, seconds), 6)
        m["calls"] += calls
        m["peak_memory_bytes"] = _peak_rss_bytes()
        m["rss_bytes"] = _rss_bytes()

    @contextmanager
    def timed(self, name: str) -> Iterator[None]:
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.add(name, time.perf_counter() - t0)

    def copy(self) -> Modules:
        out = Modules()
        out.modules = {k: dict(v) for k, v in self.modules.items()}
        return out


# ---------------------------------------------------------------------------------------------
# Feasibility screening (robot gate or proxy reach check), memoised per plan
# ---------------------------------------------------------------------------------------------
class Screening:
    """The motion layer's screening for one trial's scene; each plan is screened once.

    ``callback`` is the planners' ``(plan, scene) -> violations``; with the robot, the object
    also stands in for the gate in :func:`agrilogic.sim.execute.execute_plan`, so the execution
    reuses the verdict the planner got instead of screening again.
    """

    def __init__(self, gate: Any | None, scene: Mapping[str, Any]) -> None:
        self.gate = gate
        self.scene = scene
        self.seconds = 0.0
        self.calls = 0
        self._reports: dict[str, Any] = {}

    # the FeasibilityGate interface execute_robot_plan uses
    @property
    def robot(self) -> Any:
        return self.gate.robot  # type: ignore[union-attr]

    @property
    def config(self) -> Any:
        return self.gate.config  # type: ignore[union-attr]

    def screen(self, plan: Mapping[str, Any], scene: Mapping[str, Any] | None = None,
               scene_dir: Any = None, **_: Any) -> Any:
        key = json.dumps(plan, sort_keys=True, default=str)
        if key not in self._reports:
            t0 = time.perf_counter()
            try:
                self._reports[key] = self.gate.screen(plan, scene or self.scene)  # type: ignore[union-attr]
            finally:
                self.seconds += time.perf_counter() - t0
                self.calls += 1
        return self._reports[key]

    def violations(self, plan: Mapping[str, Any]) -> tuple[Violation, ...]:
        """The feasibility violations of ``plan`` (errors and warnings)."""
        if self.gate is None:
            return self._proxy(plan)
        try:
            return tuple(self.screen(plan).violations)
        except AgrilogicError as exc:
            code = "bad_depth" if "depth" in type(exc).__name__.lower() else "bad_camera"
            return (Violation("feasibility", "error", code, f"the scene cannot be screened: {exc.one_line()}",
                              rule="motion/feasibility.py:screen"),)

    def callback(self, plan: dict[str, Any], scene: Mapping[str, Any]) -> tuple[Violation, ...]:
        return self.violations(plan)

    def _proxy(self, plan: Mapping[str, Any]) -> tuple[Violation, ...]:
        """The kinematic proxy's executability check: every object placed and within reach."""
        from agrilogic.sim.execute import ExecConfig, _points_b, _validate

        if not plan.get("actions"):
            return ()
        key = json.dumps(plan, sort_keys=True, default=str)
        if key not in self._reports:
            t0 = time.perf_counter()
            try:
                self._reports[key] = _validate(dict(plan), dict(self.scene), ExecConfig(),
                                               _points_b(dict(self.scene)))
            finally:
                self.seconds += time.perf_counter() - t0
                self.calls += 1
        reasons = self._reports[key]
        out = []
        for text in reasons:
            step = None
            head = text.split(":", 1)[0]
            if head.startswith("action "):
                try:
                    step = int(head.split()[1]) + 1
                except ValueError:
                    step = None
            code = "out_of_reach" if "reach" in text else "not_executable"
            out.append(Violation("feasibility", "error", code, text, rule="agrilogic/sim/execute.py:_validate",
                                 step=step))
        return tuple(out)

    def steps(self, plan: Mapping[str, Any]) -> list[dict[str, Any]]:
        """Per action: feasible, and (robot) IK / collision / path verdicts read off the codes."""
        found = [v for v in self.violations(plan) if v.is_error]
        out = []
        for k, a in enumerate(plan.get("actions") or []):
            mine = [v for v in found if v.step == k + 1]
            codes = {v.code for v in mine}
            robot = self.gate is not None
            out.append({
                "index": k, "primitive": str(a.get("primitive")),
                "object_id": int(a["object_id"]) if isinstance(a.get("object_id"), int) else -1,
                "feasible": not mine,
                "ik_ok": (not codes & {"ik_unreachable", "joint_limits"}) if robot else None,
                "collision_free": (not any(c.startswith("collision") or c == "self_collision" for c in codes)
                                   if robot else None),
                "path_found": ("no_path" not in codes) if robot else None,
                "reason": "; ".join(v.message for v in mine) or None,
            })
        return out


# ---------------------------------------------------------------------------------------------
# Observation and perception
# ---------------------------------------------------------------------------------------------
def observe(spec: TrialSpec, cfg: TrialConfig, arms: Any | None) -> Any:
    """The trial's live scene: the first canopy variant whose labels match the scenario."""
    from agrilogic.sim.bundle import build_scene
    from agrilogic.sim.canopy import get_scenario

    intended = get_scenario(spec.scenario).intended
    scene = None
    for variant in range(max(1, cfg.max_variants)):
        if scene is not None:
            scene.close()
        scene = build_scene(spec.seed, spec.scenario, cfg.width, cfg.height, variant,
                            arms=cfg.arms, robot=arms.mjcf if arms is not None else None)
        if (scene.labels["task"], scene.labels["cooperation"]) == intended:
            break
    assert scene is not None
    scene.labels["matches_scenario"] = (scene.labels["task"], scene.labels["cooperation"]) == intended
    return scene


def _camera_point(obj: dict[str, Any], camera: Mapping[str, Any], depth_m: Any, fallback_m: float) -> None:
    """Give a perceived object the depth and ``center_3d`` the motion layer reads (Eq. 24)."""
    from motion.depth import box_median_depth

    x1, y1, x2, y2 = (float(v) for v in obj["bbox"])
    z = box_median_depth(depth_m, (x1, y1, x2, y2))
    if not math.isfinite(z) or z <= 0:
        z = fallback_m
    u, v = 0.5 * (x1 + x2), 0.5 * (y1 + y2)
    fx, fy, cx, cy = (float(camera[k]) for k in ("fx", "fy", "cx", "cy"))
    obj["depth"] = round(z, 4)
    obj["center_3d"] = [round((u - cx) / fx * z, 4), round((v - cy) / fy * z, 4), round(z, 4)]


def perceive(cfg: TrialConfig, spec: TrialSpec, sim: Any, image_path: Path | None) -> dict[str, Any] | None:
    """The perception module's scene graph (None for ``gt``: the planner reads the ground truth).

    Objects are placed from the rendered depth image (box median), so the motion layer and
    the executor act on what was perceived, not on the truth.
    """
    import numpy as np

    kind, arg, scale = parse_perception(cfg.perception)
    if kind == "gt":
        return None
    gt = sim.graph
    if kind == "noise":
        from perception.errors import perturb_scene, preset, scale_relations

        model = preset(str(arg))
        if scale != 1.0:
            model = scale_relations(model, scale)
        raw = perturb_scene(gt, model, spec.seed).to_json()
    else:
        if image_path is None:
            raise InputError("--perception", "sgg perception needs the trial image on disk")
        raw = _predictor(str(arg), cfg.gates).scene(image_path, scene_id=str(gt["scene_id"]))
        raw.pop("depth_image", None)
    depth = np.asarray(sim.obs.depth_m, dtype=np.float64)
    valid = depth[depth > 0]
    fallback = float(np.median(valid)) if valid.size else 0.5
    camera = gt["camera"]
    raw["camera"] = camera
    raw.setdefault("image", gt.get("image"))
    by_id = {int(o["id"]): o for o in gt["objects"]}
    matches = (_match_by_id(raw["objects"], by_id) if kind == "noise"
               else _match_by_iou(raw["objects"], gt["objects"]))
    for obj in raw["objects"]:
        _camera_point(obj, camera, depth, fallback)
        truth = matches.get(int(obj["id"]))
        if truth is not None:  # the simulated part it shows: the executor measures visibility on it
            obj["gt_id"] = int(truth["id"])
            obj["sim_part"] = truth["sim_part"]
            obj["visible_fraction"] = truth["visible_fraction"]
        else:  # a false detection: nothing in the simulation behind it
            obj["sim_part"] = None
            obj["visible_fraction"] = 0.0
    return raw


def _match_by_id(objects: Sequence[Mapping[str, Any]], by_id: Mapping[int, Any]) -> dict[int, Any]:
    """The error model keeps the ids of surviving ground-truth objects (false ones get new ids)."""
    return {int(o["id"]): by_id[int(o["id"])] for o in objects if int(o["id"]) in by_id}


def _iou(a: Sequence[float], b: Sequence[float]) -> float:
    ix = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = ix * iy
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


def _match_by_iou(objects: Sequence[Mapping[str, Any]], truth: Sequence[Mapping[str, Any]],
                  min_iou: float = 0.5) -> dict[int, Any]:
    """Greedy one-to-one matching of detections to ground-truth objects, best IoU first."""
    pairs = sorted(((_iou(o["bbox"], t["bbox"]), int(o["id"]), int(t["id"])) for o in objects for t in truth),
                   key=lambda x: (-x[0], x[1], x[2]))
    by_id = {int(t["id"]): t for t in truth}
    used_o: set[int] = set()
    used_t: set[int] = set()
    out: dict[int, Any] = {}
    for iou, oid, tid in pairs:
        if iou < min_iou:
            break
        if oid in used_o or tid in used_t:
            continue
        used_o.add(oid)
        used_t.add(tid)
        out[oid] = by_id[tid]
    return out


# ---------------------------------------------------------------------------------------------
# Planning
# ---------------------------------------------------------------------------------------------
def _violation_json(v: Violation) -> dict[str, Any]:
    out = v.to_json()
    out.setdefault("args", list(v.objects))
    return out


def _violation_from_json(v: Mapping[str, Any]) -> Violation:
    return Violation(v["category"], v["severity"], v["code"], v["message"], tuple(v.get("objects", ())),
                     v.get("rule", ""), v.get("step"), v.get("detail"))


def _attempt(index: int, kind: str, prompt: str | None, raw: str | None, plan: Any, error: str | None,
             check: Any, repair: str | None = None, latency_s: float = 0.0) -> dict[str, Any]:
    return {"index": index, "kind": kind, "prompt": prompt, "raw": raw,
            "parse": {"ok": error is None, "plan": plan if isinstance(plan, dict) else None, "error": error},
            "violations": [] if check is None else [_violation_json(v) for v in check.violations],
            "hallucinated": bool(check is not None and check.hallucination),
            "repair": repair, "latency_s": round(max(0.0, latency_s), 6)}


@dataclass
class Decision:
    """What planning produced for one planner: attempts, the accepted plan or the failure."""

    attempts: list[dict[str, Any]]
    plan: dict[str, Any] | None
    failure: dict[str, str] | None
    final: Any  # the final candidate's CheckResult (None: nothing parsed)
    hallucination: bool
    extra: dict[str, Any] = field(default_factory=dict)


def _errors(check: Any, category: str) -> list[Violation]:
    return [v for v in check.violations if v.is_error and v.category == category]


def plan_rules(facts: Any, rules: Any, verifier: Any, screening: Screening | None,
               modules: Modules) -> Decision:
    """Algorithm 1, verified; then (not inside planning: the rule planner cannot re-plan) screened."""
    from agrilogic.planners.rules import RulePlanner

    planner = RulePlanner(rules, verifier)
    t0 = time.perf_counter()
    trace, plan = planner.decide(facts)
    modules.add("plan", time.perf_counter() - t0)
    with modules.timed("verify"):
        check = verifier.check(facts, plan)
    extra = {"trace": trace.to_json()}
    attempts = [_attempt(0, "generate", None, None, plan, None, check, latency_s=time.perf_counter() - t0)]
    if not check.valid:
        msg = "; ".join(v.message for v in check.errors) or "rejected"
        return Decision(attempts, None, {"stage": "verify", "message": f"the rule plan is invalid: {msg}"},
                        check, check.hallucination, extra)
    if screening is not None:
        found = screening.violations(plan)
        if found:
            check = verifier.check(facts, plan, extra=found)
            attempts[0]["violations"] = [_violation_json(v) for v in check.violations]
    return Decision(attempts, plan, None, check, check.hallucination, extra)


def plan_asp(facts: Any, rules: Any, verifier: Any, screening: Screening | None, scene_json: Mapping[str, Any],
             modules: Modules, group: str = "planner") -> Decision:
    """The solver planner; each motion-gate rejection is a logged re-plan ("repair") attempt.

    ``group``: the rule group it plans with (``planner_conservative`` with ``--confidence conservative``).
    """
    from agrilogic.planners.asp import AspPlanner

    callback = screening.callback if screening is not None else None
    planner = AspPlanner(rules, verifier, feasibility=callback, scene_json=scene_json, group=group)
    before = screening.seconds if screening is not None else 0.0
    t0 = time.perf_counter()
    result = planner.plan(facts)
    total = time.perf_counter() - t0
    gate_s = (screening.seconds - before) if screening is not None else 0.0
    modules.add("plan", total - gate_s)
    replans = list(result.extra.get("replans", []))
    attempts = []
    for k, r in enumerate(replans):
        check = verifier.check(facts, r["plan"], extra=[_violation_from_json(v) for v in r["violations"]])
        attempts.append(_attempt(k, "generate" if k == 0 else "repair", None, None, r["plan"], None, check,
                                 repair="re-plan with the infeasible primitives forbidden"))
    extra = {"cost": result.extra.get("cost"), "preferences": result.extra.get("preferences")}
    if result.plan is None:
        reason = str((result.extra.get("failure") or {}).get("reason", "no plan"))
        stage = "feasibility" if replans else "planner"
        final = None
        if attempts:
            last = replans[-1]
            final = verifier.check(facts, last["plan"], extra=[_violation_from_json(v) for v in last["violations"]])
        return Decision(attempts, None, {"stage": stage, "message": reason}, final,
                        bool(final is not None and final.hallucination), extra)
    check = result.verification
    attempts.append(_attempt(len(attempts), "generate" if not attempts else "repair", None, None,
                             result.plan, None, check))
    if check is None or not check.valid:
        return Decision(attempts, None, {"stage": "verify", "message": "the solver's plan failed verification"},
                        check, bool(check is not None and check.hallucination), extra)
    return Decision(attempts, result.plan, None, check, check.hallucination, extra)


class PrefixCachedBackend:
    """The language-model backend with a deterministic start state for every decision.

    llama.cpp reuses the KV cache of the previous prompt's common prefix. Left alone, the
    state a decision starts from would depend on which trial the worker ran before, and the
    same trial could sample differently in a serial and a parallel run. So the first attempt of
    each decision starts from one fixed state: the prompt's text before the FACTs (the same for
    every scene), evaluated once per process from an empty cache and saved; later decisions load
    it. Repairs of the same decision then reuse the cache as usual.
    """

    def __init__(self, inner: Any, facts_text: str) -> None:
        self.inner = inner
        self.name = getattr(inner, "name", type(inner).__name__)
        self.model_path = getattr(inner, "model_path", None)
        self.facts_text = facts_text
        self._first = True
        if hasattr(inner, "grammar"):
            self.grammar = inner.grammar

    def generate(self, request: Any) -> Any:
        if self._first:
            self._first = False
            self._restore(request.prompt)
        return self.inner.generate(request)

    def _restore(self, prompt: str) -> None:
        llm = getattr(self.inner, "llm", None)
        if llm is None or not hasattr(llm, "reset"):
            return  # an HTTP backend: nothing local to reset
        llm.reset()
        cut = prompt.find(self.facts_text)
        if cut <= 0 or not all(hasattr(llm, a) for a in ("save_state", "load_state", "eval")):
            return
        full = self.inner.prompt_tokens(prompt)
        head = self.inner.prompt_tokens(prompt[:cut])
        n = 0
        for a, b in zip(full, head, strict=False):
            if a != b:
                break
            n += 1
        n -= 1  # keep the boundary token out: it may merge differently with what follows
        if n < 8:
            return
        key = ("llm-prefix", id(llm), tuple(full[:n]))
        state = _CACHE.get(key)
        if state is None:
            llm.eval(list(key[2]))
            _CACHE[key] = llm.save_state()
        else:
            llm.load_state(state)


def plan_llm(facts: Any, verifier: Any, spec: PlannerSpec, seed: int, screening: Screening | None,
             scene_json: Mapping[str, Any], modules: Modules) -> Decision:
    """Algorithm 2 with the language model; the KV cache is cleared first (determinism)."""
    from agrilogic.planners.llm import LLMOptions, LLMPlanner

    opts = {k: v for k, v in spec.llm.items() if k in {f.name for f in dataclasses.fields(LLMOptions)}}
    opts.update(decoding=spec.decoding or "free", seed=int(seed), log_path=None)
    backend = PrefixCachedBackend(_llm_backend(opts), facts.to_text())
    callback = screening.callback if screening is not None else None
    planner = LLMPlanner(LLMOptions(**opts), backend=backend, verifier=verifier, feasibility=callback)
    before = screening.seconds if screening is not None else 0.0
    outcome = planner.decide(facts, scene_json)
    gate_s = (screening.seconds - before) if screening is not None else 0.0
    attempts = []
    n = len(outcome.attempts)
    gen_first = gen_repair = verify_s = 0.0
    for k, a in enumerate(outcome.attempts):
        if k == 0:
            gen_first += a.generation_s
        else:
            gen_repair += a.generation_s
        verify_s += a.verification_s
        nxt = outcome.attempts[k + 1].prompt if k + 1 < n else None
        repair = None
        if nxt is not None:
            repair = "\n".join(f"- {p}" for p in a.problems())
        d = _attempt(k, "generate" if k == 0 else "repair", a.prompt, a.raw, a.plan, a.parse_error,
                     a.verification, repair=repair, latency_s=a.generation_s + a.verification_s)
        d["tokens_in"], d["tokens_out"] = a.tokens_in, a.tokens_out
        d["generation_s"], d["verification_s"] = round(a.generation_s, 6), round(a.verification_s, 6)
        attempts.append(d)
    modules.add("plan", gen_first)
    if n > 1:
        modules.add("repair", gen_repair, calls=n - 1)
    modules.add("verify", max(0.0, verify_s - gate_s), calls=n)
    extra = {"repairs": outcome.repairs,
             "tokens_out": sum(a.tokens_out for a in outcome.attempts),
             "tokens_in": sum(a.tokens_in for a in outcome.attempts)}
    if outcome.plan is not None:
        return Decision(attempts, outcome.plan, None, outcome.verification, outcome.hallucination, extra)
    last = outcome.attempts[-1] if outcome.attempts else None
    if last is None:
        stage = "planner"
    elif last.parse_error is not None:
        stage = "timeout" if "exceeded" in last.parse_error or "no answer within" in last.parse_error else "parse"
    elif last.verification is not None and last.verification.errors and all(
            v.category == "feasibility" for v in last.verification.errors):
        stage = "feasibility"
    else:
        stage = "repair_budget" if n > 1 else "verify"
    final = last.verification if last is not None else None
    return Decision(attempts, None, {"stage": stage, "message": outcome.failure or "no plan"}, final,
                    outcome.hallucination, extra)


# ---------------------------------------------------------------------------------------------
# Flags, evidence, execution
# ---------------------------------------------------------------------------------------------
def validity_flags(final: Any, hallucination: bool) -> dict[str, bool]:
    """PSR, FnE, CAS of the final candidate, and the trial-level hallucination flag."""
    if final is None or final.plan is None:
        return {"psr": False, "fne": False, "cas": False, "hallucination": bool(hallucination)}
    schema_ok = not _errors(final, "schema")
    return {"psr": schema_ok and not _errors(final, "precondition"),
            "fne": schema_ok and not _errors(final, "feasibility"),
            "cas": schema_ok and not _errors(final, "sequence"),
            "hallucination": bool(hallucination or final.hallucination)}


def occluded_by_flexible(atoms: Sequence[str], target: int) -> bool:
    from agrilogic.eval.campaign_log import occluded_by_flexible as f

    return f(list(atoms), target)


def _reset(sim: Any) -> None:
    """Back to the state the scene was observed in (fresh MjData, arms at home)."""
    import mujoco

    model, data = sim.compiled.model, sim.data
    mujoco.mj_resetData(model, data)
    robot = getattr(sim.compiled, "robot", None)
    if robot is not None and sim.compiled.arms == "robot":
        robot.apply_home(model, data)
    mujoco.mj_forward(model, data)


def _execute(sim: Any, plan: dict[str, Any], scene_json: dict[str, Any], screening: Screening | None,
             real_ids: set[int], modules: Modules) -> dict[str, Any]:
    """Run an accepted, feasible plan in the simulation; the executor acts on the perceived scene."""
    from agrilogic.sim.execute import ExecConfig, execute_plan

    if plan["task"] == "idle" or not plan.get("actions"):
        return {"executed": True, "success": True, "abort_reason": None, "exec_time_s": 0.0,
                "effect": "idle: nothing to execute", "safety_events": [], "outcome": "success_safe"}
    _reset(sim)
    saved = sim.graph
    sim.graph = scene_json
    try:
        with modules.timed("execute"):
            gate = screening if (screening is not None and screening.gate is not None) else None
            outcome = execute_plan(sim, plan, ExecConfig(), gate=gate)
    finally:
        sim.graph = saved
    events = [{"t_s": round(max(0.0, e.time_s), 3), "kind": e.kind,
               "detail": f"{e.arm} arm{' ' + e.link if e.link else ''} on part {e.part_id}: {e.force_n:.2f} N"}
              for e in outcome.events]
    out: dict[str, Any] = {"outcome": outcome.outcome, "mode": outcome.mode,
                           "visible_fraction_before": outcome.visible_fraction_before,
                           "visible_fraction_after": outcome.visible_fraction_after,
                           "actions": [{"index": a.index, "primitive": a.primitive, "arm": a.arm,
                                        "object_id": a.object_id, "reached": a.reached,
                                        "error_m": round(a.error_m, 4)} for a in outcome.actions]}
    if outcome.aborted:  # the validity gate passed, so this is the physical layer's refusal
        out.update(executed=False, success=False, abort_reason="infeasible", exec_time_s=None,
                   effect=None, safety_events=[], reasons=list(outcome.abort_reasons))
        return out
    target = plan.get("target_id")
    real = not isinstance(target, int) or target in real_ids
    success = bool(outcome.success and real)
    if not real:
        effect = f"approached object {target}, which does not exist (a false detection)"
    elif outcome.visible_fraction_after is not None:
        effect = (f"occluder pushed: target visible {outcome.visible_fraction_before:.2f} -> "
                  f"{outcome.visible_fraction_after:.2f}"
                  + ("" if outcome.success else " (not cleared)"))
    else:
        effect = "access pose reached" if outcome.success else "access pose missed"
    out.update(executed=True, success=success, abort_reason=None, exec_time_s=round(outcome.time_s, 3),
               effect=effect, safety_events=events)
    return out


def _reference(labels: Mapping[str, Any]) -> dict[str, Any]:
    target = labels.get("target_id")
    return {"task": str(labels["task"]), "cooperation": bool(labels["cooperation"]),
            "target_id": None if target is None else int(target), "rule": str(labels.get("rule", "")),
            "matches_scenario": bool(labels.get("matches_scenario", True))}


# ---------------------------------------------------------------------------------------------
# The trial
# ---------------------------------------------------------------------------------------------
def run_trial(spec: TrialSpec, cfg: TrialConfig, planners: Sequence[PlannerSpec],
              run_dir: str | Path | None = None) -> list[dict[str, Any]]:
    """Run one trial for every planner in ``planners``; returns one record per planner.

    ``run_dir``: where the trial's image is written (``trials/<pair>/rgb.png``); None skips it.
    """
    os.environ.setdefault("MUJOCO_GL", "egl")
    from agrilogic.eval.trial_confidence import assess, planner_group
    from agrilogic.facts import build_facts
    from agrilogic.gates import GateConfig
    from agrilogic.planners.rules import RulePlanner
    from agrilogic.scene import scene_from_json

    t_start = time.perf_counter()
    shared = Modules()
    arms = _arms(cfg.robot) if cfg.arms == "robot" else None
    kind, arg, _ = parse_perception(cfg.perception)
    if kind == "sgg":  # load torch before the first EGL render: the other order crashes torchvision
        with shared.timed("sgg_load"):
            _predictor(str(arg), cfg.gates)
    with shared.timed("render"):
        sim = observe(spec, cfg, arms)
    try:
        image_rel: str | None = None
        image_path: Path | None = None
        if run_dir is not None:
            folder = Path(run_dir) / TRIALS_DIR / spec.pair_id
            folder.mkdir(parents=True, exist_ok=True)
            image_path = folder / "rgb.png"
            if not image_path.exists():
                from PIL import Image

                tmp = folder / ".rgb.png.tmp"
                Image.fromarray(sim.obs.rgb).save(tmp, format="PNG")
                os.replace(tmp, image_path)
            image_rel = f"{TRIALS_DIR}/{spec.pair_id}/rgb.png"
        gt_graph = sim.graph
        with shared.timed("sgg"):
            predicted = perceive(cfg, spec, sim, image_path)
        rules, verifier = _rules(cfg)
        with shared.timed("facts"):
            gt_facts = build_facts(scene_from_json(gt_graph, str(gt_graph["scene_id"])), GateConfig(k_rel=GT_K_REL))
            scene_json = predicted if predicted is not None else gt_graph
            admitted = build_facts(scene_from_json(scene_json, str(scene_json["scene_id"])),
                                   GateConfig(cfg.tau_det, cfg.effective_k_rel))
        with shared.timed("baseline"):
            trace, baseline_plan = RulePlanner(rules, verifier).decide(admitted)
        baseline = {"planner": "rules", "task": trace.task, "cooperation": bool(baseline_plan["cooperation"]),
                    "target_id": baseline_plan["target_id"]}
        gt_atoms, admitted_atoms = list(gt_facts.atoms()), list(admitted.atoms())
        real_ids = ({int(o["id"]) for o in gt_graph["objects"]} if predicted is None
                    else {int(o["id"]) for o in predicted["objects"] if "gt_id" in o})
        reference = _reference(sim.labels)
        records = []
        for pspec in planners:
            t_planner = time.perf_counter()
            modules = shared.copy()
            gate = dataclasses.replace(arms.gate, seed=spec.seed) if arms is not None else None
            screening = Screening(gate, scene_json)
            if pspec.name == "rules":
                decision = plan_rules(admitted, rules, verifier, screening, modules)
            elif pspec.name == "asp":
                decision = plan_asp(admitted, rules, verifier, screening, scene_json, modules,
                                    planner_group(cfg.confidence, "asp"))
            elif pspec.name == "llm":
                decision = plan_llm(admitted, verifier, pspec, spec.seed, screening, scene_json, modules)
            else:
                raise InputError("--planner", f"unknown planner {pspec.name!r}")
            plan = decision.plan
            feasibility: dict[str, Any] = {"checked": False, "feasible": None, "steps": [], "violations": []}
            if plan is not None:
                found = screening.violations(plan)
                feasibility = {"checked": True, "feasible": not any(v.is_error for v in found),
                               "steps": screening.steps(plan), "violations": [_violation_json(v) for v in found],
                               "screener": "robot" if screening.gate is not None else "proxy"}
            flags = validity_flags(decision.final, decision.hallucination)
            candidate = decision.attempts[-1]["parse"]["plan"] if decision.attempts else None
            if plan is None and candidate is not None and flags["fne"]:
                # the logic gate stopped this candidate before the motion layer saw it: screen it
                # now, so FnE says whether it was executable rather than that nobody looked
                flags["fne"] = not any(v.is_error for v in screening.violations(candidate))
            if screening.calls:
                modules.add("feasibility", screening.seconds, calls=screening.calls)
            conf = None
            if cfg.confidence != "off":
                with modules.timed("confidence"):
                    conf = assess(cfg.confidence, pspec.name, rules, admitted, plan, feasibility["feasible"] is True)
            execution: dict[str, Any]
            if plan is None:
                stage = (decision.failure or {}).get("stage")
                execution = {"executed": False, "success": False,
                             "abort_reason": "infeasible" if stage == "feasibility" else "invalid_plan",
                             "exec_time_s": None, "effect": None, "safety_events": []}
            elif not feasibility["feasible"]:
                execution = {"executed": False, "success": False, "abort_reason": "infeasible",
                             "exec_time_s": None, "effect": None, "safety_events": []}
            elif conf is not None and conf.withheld:  # re-observe: the plan is not released
                execution = {"executed": False, "success": False, "abort_reason": None, "exec_time_s": None,
                             "effect": "re-observe: the decision rests on uncertain FACTs "
                                       + ", ".join(conf.uncertain_facts), "safety_events": []}
                plan = None
            elif not cfg.execute:
                execution = {"executed": False, "success": False, "abort_reason": None, "exec_time_s": None,
                             "effect": None, "safety_events": [], "skipped": True}
            else:
                execution = _execute(sim, plan, scene_json, screening, real_ids, modules)
            evidence_target = (plan["target_id"] if plan is not None and plan["cooperation"]
                               else reference["target_id"])
            config = {**pspec.to_json(), "perception": cfg.perception, "mix": cfg.mix,
                      "scenario": spec.scenario, "pair": spec.pair_id, "index": spec.index,
                      "max_repairs": int(pspec.llm.get("max_repairs", 3)) if pspec.name == "llm" else 0,
                      "gates": cfg.gates, "constants": dict(c.split("=", 1) for c in cfg.constants if "=" in c),
                      "arms": cfg.arms, "robot": arms.label if arms is not None else None,
                      "robot_path": cfg.robot, "rules": list(cfg.rules),
                      "width": cfg.width, "height": cfg.height, "execute": cfg.execute,
                      "confidence": cfg.confidence,
                      "variant": int(gt_graph["sim"]["variant"])}
            record: dict[str, Any] = {
                "schema_version": SCHEMA_VERSION,
                "trial_id": trial_id(spec.pair_id, pspec.label),
                "seed": int(spec.seed),
                "config": config,
                "scene": {"scene_id": str(gt_graph["scene_id"]), "image": image_rel, "depth": None,
                          "ground_truth": gt_graph, "predicted": predicted},
                "facts": {"ground_truth": gt_atoms, "admitted": admitted_atoms, "gates": admitted.gates.to_json()},
                "reference": reference,
                "attempts": decision.attempts,
                "plan": plan,
                "failure": decision.failure,
                "feasibility": feasibility,
                "execution": execution,
                "flags": flags,
                "baseline": baseline,
                "planner_extra": decision.extra,
            }
            if conf is not None:
                record["confidence"] = conf.to_json()
            if evidence_target is not None:
                record["occlusion_evidence"] = {
                    "ground_truth": occluded_by_flexible(gt_atoms, int(evidence_target)),
                    "admitted": occluded_by_flexible(admitted_atoms, int(evidence_target))}
            shared_s = sum(m["latency_s"] for m in shared.modules.values())
            record["timing"] = {"total_s": round(shared_s + time.perf_counter() - t_planner, 6),
                                "modules": modules.modules, "wall_s": round(time.perf_counter() - t_start, 6)}
            records.append(record)
        return records
    finally:
        sim.close()


def strip_timing(value: Any) -> Any:
    """``value`` without the wall-time and memory fields (:data:`TIMING_KEYS`): what must be
    identical between two runs of the same trial."""
    if isinstance(value, dict):
        return {k: strip_timing(v) for k, v in value.items() if k not in TIMING_KEYS}
    if isinstance(value, list):
        return [strip_timing(v) for v in value]
    return value
