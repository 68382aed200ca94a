"""The language-model planner: a local model reads only the FACTs, the clingo verifier judges.

Public API (the modules themselves are implementation):

- :class:`LLMPlanner`, :class:`LLMOptions` — the planner (``agrilogic plan --planner llm``).
- :class:`LlamaCppBackend`, :class:`HttpBackend`, :class:`GenerationRequest`,
  :class:`Generation` and the fault types — text generation.
- :func:`run_loop`, :class:`Attempt`, :class:`LoopResult` — Algorithm 2's verify-and-repair loop.
- :func:`build_grammar`, :func:`schema_to_gbnf`, :class:`Grammar` — the decoding modes.
- :class:`PromptTemplate` — the editable prompt (``agrilogic/prompts/plan.txt``).
- :func:`add_llm_arguments`, :func:`llm_options_from_args` — the CLI options.
"""

from agrilogic.planners.llm.backend import (
    Backend,
    BackendFault,
    BackendTimeout,
    BackendUnavailable,
    Generation,
    GenerationRequest,
)
from agrilogic.planners.llm.cli_args import llm_options_from_args
from agrilogic.planners.llm.embedded import embedded_model_path
from agrilogic.planners.llm.gbnf import Grammar, GrammarError, schema_to_gbnf
from agrilogic.planners.llm.grammar import build_grammar, facts_schema
from agrilogic.planners.llm.http_backend import HttpBackend
from agrilogic.planners.llm.llama_backend import LlamaCppBackend
from agrilogic.planners.llm.loop import (
    Attempt,
    FeasibilityGate,
    LoopResult,
    parse_candidate,
    run_loop,
)
from agrilogic.planners.llm.planner import LLMOptions, LLMPlanner, make_backend
from agrilogic.planners.llm.prompt import Feedback, PromptTemplate, default_prompt_path
from agrilogic.planners.llm_options import DECODINGS, DEFAULT_MAX_REPAIRS, add_llm_arguments

__all__ = [
    "DECODINGS", "DEFAULT_MAX_REPAIRS", "Attempt", "Backend", "BackendFault", "BackendTimeout",
    "BackendUnavailable", "FeasibilityGate", "Feedback", "Generation", "GenerationRequest",
    "Grammar", "GrammarError", "HttpBackend", "LLMOptions", "LLMPlanner", "LlamaCppBackend",
    "LoopResult", "PromptTemplate", "add_llm_arguments", "build_grammar", "default_prompt_path",
    "embedded_model_path", "facts_schema", "llm_options_from_args", "make_backend",
    "parse_candidate", "run_loop", "schema_to_gbnf",
]
