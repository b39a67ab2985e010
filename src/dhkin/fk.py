"""Single D-H link transforms, as pure tensor functions.

The parameters are defined once, in :mod:`dhkin.links`. :func:`dh_standard` and
:func:`dh_modified` are the two conventions' link matrices ``A_i``; :meth:`dhkin.DHRobot.fk` and
:meth:`dhkin.DHRobot.fk_all` chain them through the generated programs of :mod:`dhkin._engine`,
which compute the same products (and are tested against these functions).
"""

from __future__ import annotations

import torch

__all__ = ["dh_modified", "dh_standard"]


def dh_standard(
    theta: torch.Tensor, d: torch.Tensor, a: torch.Tensor, alpha: torch.Tensor
) -> torch.Tensor:
    """Standard D-H link transform ``Rz(theta) Tz(d) Tx(a) Rx(alpha)``.

    Args:
        theta: Joint angle, (...) rad.
        d: Link offset, (...) m.
        a: Link length, (...) m.
        alpha: Link twist, (...) rad.

    Returns:
        Homogeneous transforms, (..., 4, 4), broadcast over the inputs.
    """
    theta, d, a, alpha = torch.broadcast_tensors(theta, d, a, alpha)
    ct, st, ca, sa = theta.cos(), theta.sin(), alpha.cos(), alpha.sin()
    z, o = torch.zeros_like(ct), torch.ones_like(ct)
    rows = [ct, -st * ca, st * sa, a * ct, st, ct * ca, -ct * sa, a * st, z, sa, ca, d, z, z, z, o]
    return torch.stack(rows, dim=-1).reshape(*ct.shape, 4, 4)


def dh_modified(
    theta: torch.Tensor, d: torch.Tensor, a: torch.Tensor, alpha: torch.Tensor
) -> torch.Tensor:
    """Modified (Craig) D-H link transform ``Rx(alpha) Tx(a) Rz(theta) Tz(d)``.

    Args:
        theta: Joint angle theta_i, (...) rad.
        d: Link offset d_i, (...) m.
        a: Link length a_{i-1}, (...) m.
        alpha: Link twist alpha_{i-1}, (...) rad.

    Returns:
        Homogeneous transforms, (..., 4, 4), broadcast over the inputs.
    """
    theta, d, a, alpha = torch.broadcast_tensors(theta, d, a, alpha)
    ct, st, ca, sa = theta.cos(), theta.sin(), alpha.cos(), alpha.sin()
    z, o = torch.zeros_like(ct), torch.ones_like(ct)
    rows = [
        ct, -st, z, a,
        st * ca, ct * ca, -sa, -sa * d,
        st * sa, ct * sa, ca, ca * d,
        z, z, z, o,
    ]  # fmt: skip
    return torch.stack(rows, dim=-1).reshape(*ct.shape, 4, 4)
