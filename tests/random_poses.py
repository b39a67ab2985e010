"""One random rigid transform for the tests, built with SciPy (independent of dhkin's rotations)."""

from __future__ import annotations

import numpy as np
import torch
from scipy.spatial.transform import Rotation


def random_transform(
    rng: np.random.Generator | torch.Generator,
    shape: tuple[int, ...] = (),
    *,
    angle: float = 2.0,
    reach: float = 1.0,
    dtype: torch.dtype = torch.float64,
) -> torch.Tensor:
    """Random rigid transforms, (*shape, 4, 4).

    The rotation vector's entries are uniform in [-angle, angle] rad and the translation's in
    [-reach, reach] m, drawn from ``rng`` (a NumPy or a torch generator).
    """
    if isinstance(rng, torch.Generator):
        u = (torch.rand(*shape, 6, generator=rng, dtype=torch.float64) * 2.0 - 1.0).numpy()
    else:
        u = rng.uniform(-1.0, 1.0, (*shape, 6))
    flat = u.reshape(-1, 6)
    T = np.tile(np.eye(4), (flat.shape[0], 1, 1))
    T[:, :3, :3] = Rotation.from_rotvec(angle * flat[:, :3]).as_matrix()
    T[:, :3, 3] = reach * flat[:, 3:]
    return torch.from_numpy(T.reshape(*shape, 4, 4)).to(dtype)
