"""A campaign trial as ROS 2 recordings (``agrilogic campaign ... --bag``).

``RUN/trials/<pair>/bag/<planner label>/``: one recording per planner of the trial, each opening on
its own in Foxglove or RViz (docs/ros.md). Each holds the trial's observation (the colour image
``rgb8``, the aligned depth image ``16UC1`` [mm], the camera info, ``/tf_static`` ``base_link`` ->
the camera's optical frame), ``/joint_states`` and ``/tf`` while that planner's plan was executed
(:func:`joints_while`; with the robot arms), and the decision topics (agrilogic/ros/decisions.py) of that planner's
trial record: the scene graph the planner saw (the prediction, or the ground truth under
``--perception gt``), its FACTs, the plan with every attempt, and the verdict with the final
candidate's violations, the motion screening's and the execution's result. Written atomically; a
recording already there (a resumed campaign re-running a trial it had written) is kept.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from agrilogic.ros import topics as t

if TYPE_CHECKING:
    from agrilogic.ros.sim_bag import JointRecorder
    from agrilogic.sim.bundle import SimScene

BAG_DIR = "bag"


@contextmanager
def joints_while(sim: SimScene, on: bool) -> Iterator[JointRecorder | None]:
    """A :class:`~agrilogic.ros.sim_bag.JointRecorder` sampling the arms while the block runs;
    None when ``on`` is false or the scene has no robot arms (``--arms proxy``)."""
    if not on or getattr(sim.compiled, "robot", None) is None:
        yield None
        return
    from agrilogic.ros.sim_bag import JointRecorder

    with JointRecorder(sim) as recorder:
        yield recorder


def record_decision(record: Mapping[str, Any], scene: Mapping[str, object], facts_asp: str,
                    stamp_ns: int) -> dict[str, object]:
    """The decision topics' content of one trial record (agrilogic/schemas/trial.schema.json)."""
    attempts = list(record.get("attempts") or [])
    violations = list(attempts[-1].get("violations", [])) if attempts else []
    plan = record.get("plan")
    execution = dict(record.get("execution") or {})
    feasibility = dict(record.get("feasibility") or {})
    valid = plan is not None and not any(v.get("severity") == "error" for v in violations)
    config = dict(record.get("config") or {})
    result = {"planner": config.get("planner"), "label": config.get("label"),
              "plan": plan, "attempts": attempts, "failure": record.get("failure"),
              "verification": {"valid": valid, "violations": violations}}
    verdict = {"accepted": plan is not None, "valid": valid, "violations": violations,
               "outcome": execution.get("outcome"), "failure": record.get("failure"),
               "flags": record.get("flags"), "screening": feasibility, "execution": execution}
    return {"stamp_ns": stamp_ns, "frame_id": t.OPTICAL_FRAME, "scene": dict(scene),
            "facts": {"admitted": list(record.get("facts", {}).get("admitted", []))}, "facts_asp": facts_asp,
            "result": result, "verdict": verdict, "motion": None, "timings_ms": {}}


def write_trial_bags(folder: Path, rgb: np.ndarray, depth_m: np.ndarray, camera: Mapping[str, Any],
                     scene: Mapping[str, object], facts_asp: str, records: Sequence[Mapping[str, Any]],
                     joints: Mapping[str, JointRecorder | None] | None = None) -> list[Path]:
    """Write ``folder/bag/<label>/`` for each record (module docstring); returns the recordings' paths.

    ``rgb``/``depth_m``: the trial's observation; ``camera``: the scene's camera block (with
    ``T_base_camera``); ``scene``: the scene graph the planners were given; ``facts_asp``: its
    admitted FACTs as ASP text; ``joints``: planner label -> its :func:`joints_while` recorder.
    """
    from agrilogic.eval.records.labels import file_label
    from agrilogic.ros.decisions import decision_messages
    from agrilogic.ros.sim_bag import START_NS, camera_items, motion_items, static_items
    from agrilogic.ros.writer import write_recording

    observation = camera_items(START_NS, rgb, depth_m, camera)
    out = []
    for record in records:
        label = str(dict(record.get("config") or {}).get("label", "planner"))
        path = folder / BAG_DIR / file_label(label)
        if not path.exists():
            recorder = (joints or {}).get(label)
            decision = record_decision(record, scene, facts_asp, START_NS)
            items = observation + static_items(camera, recorder)
            items += [(START_NS, topic, msg) for topic, msg in decision_messages(decision)]
            if recorder is not None:
                items += motion_items(recorder)
            write_recording(path, items)
        out.append(path)
    return out
