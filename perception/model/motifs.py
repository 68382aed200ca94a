"""Neural Motifs context and relation head (Section 3.2.3, Eqs. 11-15), in torch.

Per image, objects are put in left-to-right order of their box centres (Motifs' default
"leftright" ordering) and:

* Eq. (11) object context: C = biLSTM([f_i; W_1 p_i; pos(b_i)]), with p_i the detector's class
  distribution over Omega ∪ {bg} and pos(b_i) Motifs' box-position embedding;
* the decoding LSTM: omega_i = argmax softmax(W_o h_i), fed the previous label (teacher
  forcing in training); PredCls skips it and uses the GT labels;
* Eq. (12) edge context: D = biLSTM([c_i; W_2 emb(omega_i)]);
* Eq. (13) g_ij = (W_h d_i) ∘ (W_t d_j) ∘ u_ij, u_ij the union-box RoIAlign feature plus the
  two box masks (SGG-Benchmark's rect branch), through an MLP;
* Eq. (14) P(r | v_i, v_j) = softmax(W_r g_ij + beta[omega_i, omega_j]) over R ∪ {∅}, the
  frequency bias initialised from :mod:`perception.model.freq_bias` and trained on.

Eq. (15), s_ij = s_i * s_j * max_r P(r), is applied by the evaluator and the gates.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from agrilogic.jsonio import JsonObject


@dataclass(frozen=True)
class MotifsConfig:
    """Widths of the Motifs head (the paper's SGG-Benchmark defaults are 512 / 4096; smaller here).

    Attributes:
        hidden: LSTM hidden size per direction.
        embed: class-embedding width (W_1, W_2, the decoder's label input).
        pos: box-position embedding width.
        pair: width of g_ij (head/tail projections and the union feature).
        rect: side of the box-mask images of the rect branch (4 x pool - 1 = 27).
        rect_channels: width of the rect branch's first convolution (None: half the FPN
            channels, SGG-Benchmark's choice; smaller is much cheaper per pair on a CPU).
    """

    hidden: int = 256
    embed: int = 128
    pos: int = 64
    pair: int = 512
    rect: int = 27
    rect_channels: int | None = None

    def to_json(self) -> JsonObject:
        return asdict(self)


def box_info(boxes: torch.Tensor, width: float, height: float) -> torch.Tensor:
    """Motifs' 9-d box description: normalised corners, centre, size and area."""
    wh = torch.tensor([width, height, width, height], dtype=boxes.dtype, device=boxes.device)
    b = boxes / wh
    w, h = b[:, 2] - b[:, 0], b[:, 3] - b[:, 1]
    cx, cy = (b[:, 0] + b[:, 2]) / 2, (b[:, 1] + b[:, 3]) / 2
    return torch.stack([b[:, 0], b[:, 1], b[:, 2], b[:, 3], cx, cy, w, h, w * h], dim=1)


class ObjectContext(nn.Module):
    """Eqs. (11)-(12) and the label decoder."""

    def __init__(self, feat_dim: int, num_classes: int, cfg: MotifsConfig) -> None:
        super().__init__()
        self.num_classes = num_classes  # with background at index 0
        self.w1 = nn.Linear(num_classes, cfg.embed, bias=False)  # W_1 p_i (a soft class embedding)
        self.pos = nn.Sequential(nn.Linear(9, 32), nn.ReLU(), nn.Linear(32, cfg.pos), nn.ReLU())
        self.obj_ctx = nn.LSTM(feat_dim + cfg.embed + cfg.pos, cfg.hidden, batch_first=True, bidirectional=True)
        self.dec_embed = nn.Embedding(num_classes + 1, cfg.embed)  # +1: the start token
        self.decoder = nn.LSTMCell(2 * cfg.hidden + cfg.embed, cfg.hidden)
        self.w_o = nn.Linear(cfg.hidden, num_classes)
        self.w2 = nn.Embedding(num_classes, cfg.embed)
        self.edge_ctx = nn.LSTM(2 * cfg.hidden + cfg.embed, cfg.hidden, batch_first=True, bidirectional=True)
        self.start = num_classes

    def forward(self, feats: torch.Tensor, class_logits: torch.Tensor, boxes: torch.Tensor, size: tuple[int, int],
                labels: torch.Tensor | None = None, decode: bool = True
                ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """Context of one image's N objects.

        Args:
            labels: GT labels (1-based) for teacher forcing / PredCls, or None.
            decode: decode labels (SGCls, SGDet); with False the given labels are used.

        Returns:
            c (N, 2H) object context, d (N, 2H) edge context, decoder logits (N, C+1),
            the labels used for the edge context (1-based).
        """
        h, w = size
        order = torch.argsort((boxes[:, 0] + boxes[:, 2]) / 2, stable=True)
        inv = torch.empty_like(order)
        inv[order] = torch.arange(len(order), device=order.device)
        x = torch.cat([feats, self.w1(F.softmax(class_logits, dim=1)), self.pos(box_info(boxes, w, h))], dim=1)
        c, _ = self.obj_ctx(x[order].unsqueeze(0))
        c = c.squeeze(0)
        teacher = labels is not None and (self.training or not decode)
        used = labels[order] if teacher and labels is not None else None
        if decode or self.training:
            logits, chosen = [], []
            state: tuple[torch.Tensor, torch.Tensor] | None = None
            prev = torch.full((1,), self.start, dtype=torch.long, device=feats.device)
            for k in range(c.shape[0]):
                state = self.decoder(torch.cat([c[k:k + 1], self.dec_embed(prev)], dim=1), state)
                out = self.w_o(state[0])
                logits.append(out)
                pred = out[:, 1:].argmax(dim=1) + 1  # a foreground class, never background
                chosen.append(pred)
                prev = labels[order[k]].view(1) if self.training and labels is not None else pred.detach()
            dec_logits = torch.cat(logits, dim=0)
            if used is None:
                used = torch.cat(chosen)
        else:  # PredCls at inference: the GT labels are given, nothing to decode
            dec_logits = feats.new_zeros((c.shape[0], self.num_classes))
        assert used is not None
        d, _ = self.edge_ctx(torch.cat([c, self.w2(used)], dim=1).unsqueeze(0))
        return c[inv], d.squeeze(0)[inv], dec_logits[inv], used[inv]


class RelationHead(nn.Module):
    """Eqs. (13)-(14): the predicate posterior over R ∪ {∅} of ordered pairs."""

    def __init__(self, ctx_dim: int, pool_channels: int, pool_size: int, num_classes: int,
                 num_predicates: int, bias: np.ndarray | None, cfg: MotifsConfig) -> None:
        super().__init__()
        self.w_h = nn.Linear(ctx_dim, cfg.pair)
        self.w_t = nn.Linear(ctx_dim, cfg.pair)
        half = cfg.rect_channels or pool_channels // 2
        self.rect = nn.Sequential(
            nn.Conv2d(2, half, 7, stride=2, padding=3), nn.ReLU(), nn.BatchNorm2d(half, momentum=0.01),
            nn.MaxPool2d(3, stride=2, padding=1), nn.Conv2d(half, pool_channels, 3, padding=1), nn.ReLU(),
            nn.BatchNorm2d(pool_channels, momentum=0.01))
        self.union = nn.Sequential(nn.Flatten(), nn.Linear(pool_channels * pool_size * pool_size, cfg.pair), nn.ReLU())
        self.w_r = nn.Linear(cfg.pair, num_predicates + 1)
        self.fg_classes = num_classes  # foreground classes
        self.freq = nn.Embedding(num_classes * num_classes, num_predicates + 1)
        init = np.zeros((num_classes * num_classes, num_predicates + 1)) if bias is None else bias.reshape(
            num_classes * num_classes, num_predicates + 1)
        with torch.no_grad():
            self.freq.weight.copy_(torch.as_tensor(init, dtype=torch.float32))
        self.rect_size = cfg.rect

    def masks(self, boxes: torch.Tensor, pairs: torch.Tensor, size: tuple[int, int]) -> torch.Tensor:
        """(P, 2, S, S) binary images of the subject and object boxes on the whole image."""
        h, w = size
        s = self.rect_size
        grid = torch.arange(s, dtype=boxes.dtype, device=boxes.device)
        scaled = boxes * torch.tensor([s / w, s / h, s / w, s / h], dtype=boxes.dtype, device=boxes.device)
        out = []
        for end in (0, 1):
            b = scaled[pairs[:, end]]
            inx = (grid[None, :] >= b[:, 0:1].floor()) & (grid[None, :] <= b[:, 2:3].ceil())
            iny = (grid[None, :] >= b[:, 1:2].floor()) & (grid[None, :] <= b[:, 3:4].ceil())
            out.append((iny[:, :, None] & inx[:, None, :]).to(boxes.dtype))
        return torch.stack(out, dim=1)

    def forward(self, d: torch.Tensor, union_pool: torch.Tensor, masks: torch.Tensor, pairs: torch.Tensor,
                labels: torch.Tensor) -> torch.Tensor:
        """Logits (P, |R| + 1); labels are 1-based, the bias is indexed by foreground class."""
        u = self.union(union_pool + self.rect(masks))
        g = self.w_h(d[pairs[:, 0]]) * self.w_t(d[pairs[:, 1]]) * u
        fg = labels - 1
        beta = self.freq(fg[pairs[:, 0]] * self.fg_classes + fg[pairs[:, 1]])
        out: torch.Tensor = self.w_r(g) + beta
        return out
