"""agrilogic: scene graph -> closed FACTs -> plan -> clingo verification -> motion screening.

The public API, stage by stage (data flows one way):

- :func:`load_scene` / :class:`Scene`        the scene graph (the planner's only evidence)
- :func:`build_facts` / :class:`FactSet`     g(.), Eq. (19), behind the admission gates
- :class:`RuleSet`                           the rules in asp/ (the one definition of validity)
- :class:`Verifier` / :class:`CheckResult`   Ver(.): schema, FACT, precondition, sequence
- :func:`explain`                            explanations for people

The planners are imported from their own modules (Algorithm 1:
``from agrilogic.planners.rules import RulePlanner``): ``motion/`` and ``perception/`` import
``agrilogic.scene``, which runs this file, and must not load a planner with it.
"""

from agrilogic.errors import AgrilogicError
from agrilogic.explain import explain
from agrilogic.facts import FactSet, build_facts
from agrilogic.gates import AdmissionConfig
from agrilogic.ontology import Ontology
from agrilogic.plan import Plan
from agrilogic.scene import Scene, load_scene, scene_from_json
from agrilogic.solver.ruleset import RuleSet
from agrilogic.verify import CheckResult, Verifier
from agrilogic.violation import Violation

__version__ = "0.1.0"
__all__ = [
    "AgrilogicError", "CheckResult", "FactSet", "AdmissionConfig", "Ontology", "Plan", "RuleSet", "Scene",
    "Verifier", "Violation", "build_facts", "explain", "load_scene", "scene_from_json",
]
