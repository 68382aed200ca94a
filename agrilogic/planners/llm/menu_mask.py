"""Token-level menu decoding for ``--decoding choices`` on the in-process backend.

The choices grammar (grammar.py) admits exactly the solver's menu. llama.cpp's grammar sampler
tests every one of the vocabulary's tokens against the grammar at every step, which with Gemma 3's
262,144-token vocabulary costs about half a second per token on one core. A menu is a finite set
of texts, so the same language can be enforced by a mask instead: at each step only the next
token of some entry's own tokenization is allowed, every other logit is set to -inf. The texts
the model can produce are exactly the menu entries (only their canonical tokenizations are
offered, where the grammar would also admit other splits of the same text).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np


class MenuMask:
    """A llama-cpp-python logits processor that keeps generation on one of the menu entries.

    Args:
        sequences: the token ids of each menu entry.
        n_prompt: the prompt length [tokens]; ``input_ids`` after it are the generated tokens.
    """

    def __init__(self, sequences: Sequence[Sequence[int]], n_prompt: int) -> None:
        self.sequences = tuple(tuple(int(t) for t in s) for s in sequences)
        self.n_prompt = n_prompt

    def allowed(self, generated: Sequence[int]) -> list[int]:
        """The tokens that continue some entry whose first tokens are ``generated``."""
        k = len(generated)
        prefix = tuple(int(t) for t in generated)
        return sorted({s[k] for s in self.sequences if len(s) > k and s[:k] == prefix})

    def __call__(self, input_ids: Any, logits: Any) -> Any:
        allowed = self.allowed(list(input_ids[self.n_prompt:]))
        if not allowed:  # off the menu (cannot happen while the mask is applied): leave it
            return logits
        out = np.full_like(logits, -np.inf)
        out[allowed] = logits[allowed]
        return out
