"""Multi-resolution hash-grid encoding (Mueller et al. 2022, "Instant NGP"), pure PyTorch.

Level ``l`` has resolution ``N_l = floor(base_resolution * scale**l)`` cells per unit cube side;
each of a point's 8 surrounding grid vertices is hashed into a table of ``2**log2_table_size``
learnable feature vectors with the spatial hash ``(x * 1) ^ (y * 2654435761) ^ (z * 805459861)``
(dense indexing when the level's grid fits in the table), and the 8 features are blended
trilinearly. The levels' features are concatenated. Runs on CPU; no CUDA extension needed.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

_PRIMES = (1, 2654435761, 805459861)


class HashGridEncoding(nn.Module):
    """Encode points in the unit cube ``[0, 1]^3`` as ``levels * features_per_level`` features.

    Parameters
    ----------
    levels : int
    features_per_level : int
    log2_table_size : int
    base_resolution : int
    scale : float
        Growth of the resolution from one level to the next.
    """

    def __init__(self, levels: int = 18, features_per_level: int = 8, log2_table_size: int = 20,
                 base_resolution: int = 16, scale: float = 2.0):
        super().__init__()
        self.levels, self.features_per_level = levels, features_per_level
        self.table_size = 2**log2_table_size
        resolutions = [int(np.floor(base_resolution * scale**level)) for level in range(levels)]
        self.register_buffer("resolutions", torch.tensor(resolutions, dtype=torch.int64), persistent=False)
        sizes = [min(self.table_size, (r + 1) ** 3) for r in resolutions]
        self.register_buffer("sizes", torch.tensor(sizes, dtype=torch.int64), persistent=False)
        self.dense = [(r + 1) ** 3 <= self.table_size for r in resolutions]
        offsets = np.concatenate([[0], np.cumsum(sizes)])
        self.register_buffer("offsets", torch.tensor(offsets[:-1], dtype=torch.int64), persistent=False)
        # Instant-NGP initialisation: small uniform values
        self.table = nn.Parameter(torch.empty(int(offsets[-1]), features_per_level).uniform_(-1e-4, 1e-4))
        corners = torch.tensor([[(c >> k) & 1 for k in range(3)] for c in range(8)], dtype=torch.int64)
        self.register_buffer("corners", corners, persistent=False)

    @property
    def output_dim(self) -> int:
        return self.levels * self.features_per_level

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """``x`` : (n, 3) float in [0, 1] -> (n, levels * features_per_level) float."""
        x = x.clamp(0.0, 1.0)
        out = []
        for level in range(self.levels):
            res = int(self.resolutions[level])
            pos = x * res
            base = torch.floor(pos).to(torch.int64).clamp_(0, res - 1)
            frac = pos - base
            vertex = base[:, None, :] + self.corners[None]  # (n, 8, 3)
            if self.dense[level]:
                idx = vertex[..., 0] + (res + 1) * (vertex[..., 1] + (res + 1) * vertex[..., 2])
            else:
                idx = (vertex[..., 0] * _PRIMES[0]) ^ (vertex[..., 1] * _PRIMES[1]) ^ (vertex[..., 2] * _PRIMES[2])
                idx = idx % int(self.sizes[level])
            feats = self.table[idx + self.offsets[level]]  # (n, 8, f)
            w = torch.where(self.corners[None].bool(), frac[:, None, :], 1.0 - frac[:, None, :]).prod(-1)  # (n, 8)
            out.append((feats * w[..., None]).sum(1))
        return torch.cat(out, dim=1)
