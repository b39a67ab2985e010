"""D-H robots: a chain of :class:`~dhkin.links.Link` rows with a base, a tool and joint limits.

The parameters are defined in :mod:`dhkin.links`; the single-link transforms are in
:mod:`dhkin.fk`, and the generated programs that chain them in :mod:`dhkin._engine`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import torch

from ._checks import (
    as_float_tensor,
    check_finite,
    check_float_dtype,
    check_last_dims,
    check_rigid,
    is_compiling,
    recording,
)
from ._engine.autograd import fk_closed_form_grad
from ._engine.chain import Chain
from ._engine.jacobian import jacobian as _jacobian
from .errors import InputShapeError, InputValueError, RobotTableError
from .links import Link, Param, Prismatic, Revolute

if TYPE_CHECKING:
    import pytorch_kinematics

__all__ = ["Convention", "DHRobot"]

Convention = Literal["standard", "modified"]
_PARAMS = ("theta", "d", "a", "alpha", "offset")
_LIMITS = ("qlim", "qdlim", "qddlim", "radius")


def _as_transform(T: object, name: str) -> torch.Tensor | None:
    if T is None:
        return None
    if not isinstance(T, torch.Tensor):  # lists and arrays: straight to float64, no float32 detour
        try:
            T = torch.as_tensor(np.asarray(T, dtype=np.float64))
        except (TypeError, ValueError) as exc:
            raise RobotTableError(f"{name}: expected a (4, 4) numeric transform") from exc
    t = as_float_tensor(T, name)
    check_last_dims(t, name, (4, 4), "homogeneous transform")
    if t.requires_grad:  # only the top 3x4 block enters FK; perturbations (gradcheck) are fine
        return t
    check_rigid(t, name, error=RobotTableError)
    return t


@dataclass(frozen=True, eq=False)
class DHRobot:
    """A serial robot described by a D-H table.

    Args:
        links: The table's rows, base to tool (at least one).
        convention: ``"standard"`` (``A_i = Rz Tz Tx Rx``) or ``"modified"`` (Craig).
        base: Optional base transform, (4, 4) or batched (..., 4, 4).
        tool: Optional tool transform, (4, 4) or batched (..., 4, 4).
        name: Robot name.
        configs: Named joint configurations, name -> n joint values (rad or m).

    Example:
        >>> import dhkin, torch
        >>> arm = dhkin.DHRobot([dhkin.Revolute(a=0.5), dhkin.Revolute(a=0.5)], name="2r")
        >>> arm.fk(torch.zeros(2))[:3, 3]
        tensor([1., 0., 0.])
    """

    links: Sequence[Link]
    convention: Convention = "standard"
    base: torch.Tensor | None = None
    tool: torch.Tensor | None = None
    name: str = "robot"
    configs: Mapping[str, Sequence[float]] = field(default_factory=dict)
    _chain: Chain = field(init=False, repr=False)
    _limits: tuple[torch.Tensor, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        links = tuple(self.links)
        if len(links) == 0:
            raise RobotTableError("links: expected at least one link, got an empty table")
        for i, link in enumerate(links):
            if not isinstance(link, Link):
                raise RobotTableError(
                    f"links[{i}]: expected dhkin.Revolute or dhkin.Prismatic, "
                    f"got {type(link).__name__}"
                )
        if self.convention not in ("standard", "modified"):
            raise RobotTableError(
                f"convention: expected 'standard' or 'modified', got {self.convention!r}"
            )
        names = [link.name for link in links if link.name is not None]
        dup = sorted({x for x in names if names.count(x) > 1})
        if dup:
            raise RobotTableError(f"links: joint names must be unique, repeated: {dup}")
        object.__setattr__(self, "links", links)
        object.__setattr__(self, "base", _as_transform(self.base, "base"))
        object.__setattr__(self, "tool", _as_transform(self.tool, "tool"))
        configs: dict[str, tuple[float, ...]] = {}
        for key, values in dict(self.configs).items():
            vals = tuple(float(v) for v in values)
            if not all(math.isfinite(v) for v in vals):
                raise RobotTableError(f"configs[{key!r}]: expected finite joint values, got {vals}")
            if len(vals) != len(links):
                raise RobotTableError(
                    f"configs[{key!r}]: expected {len(links)} joint values, got {len(vals)}"
                )
            configs[str(key)] = vals
        object.__setattr__(self, "configs", configs)
        chain = Chain(links, self.convention == "modified", self.base, self.tool)
        object.__setattr__(self, "_chain", chain)
        inf = math.inf
        limits = (
            torch.tensor([link.qlim or (-inf, inf) for link in links], dtype=torch.float64),
            torch.tensor([link.qdlim or inf for link in links], dtype=torch.float64),
            torch.tensor([link.qddlim or inf for link in links], dtype=torch.float64),
            torch.tensor([link.radius for link in links], dtype=torch.float64),
        )
        object.__setattr__(self, "_limits", limits)

    # ------------------------------------------------------------------ table
    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.links)

    @property
    def revolute(self) -> tuple[bool, ...]:
        """Per joint, whether it is revolute."""
        return tuple(link.revolute for link in self.links)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint names (``q1`` .. ``qn`` unless the links name them)."""
        return tuple(link.name or f"q{i + 1}" for i, link in enumerate(self.links))

    def _stack(self, field_name: str) -> torch.Tensor:
        vals: list[Param] = [getattr(link, field_name) for link in self.links]
        tens = [v for v in vals if isinstance(v, torch.Tensor)]
        dtype = torch.promote_types(tens[0].dtype, torch.float32) if tens else torch.float64
        for t in tens[1:]:
            dtype = torch.promote_types(dtype, t.dtype)
        ts = [
            v.to(dtype) if isinstance(v, torch.Tensor) else torch.tensor(v, dtype=dtype)
            for v in vals
        ]
        return torch.stack(torch.broadcast_tensors(*ts), dim=-1)

    @property
    def theta(self) -> torch.Tensor:
        """Joint angle column of the table, (..., n) rad (without q and offset)."""
        return self._stack("theta")

    @property
    def d(self) -> torch.Tensor:
        """Link offset column, (..., n) m (without q and offset for prismatic joints)."""
        return self._stack("d")

    @property
    def a(self) -> torch.Tensor:
        """Link length column, (..., n) m (``a_{i-1}`` in a modified table)."""
        return self._stack("a")

    @property
    def alpha(self) -> torch.Tensor:
        """Link twist column, (..., n) rad (``alpha_{i-1}`` in a modified table)."""
        return self._stack("alpha")

    @property
    def offset(self) -> torch.Tensor:
        """Joint offsets, (..., n) rad or m."""
        return self._stack("offset")

    @property
    def qlim(self) -> torch.Tensor:
        """Joint limits, (n, 2) float64 rad or m; ``(-inf, inf)`` for continuous joints."""
        return self._limits[0].clone()

    @property
    def qdlim(self) -> torch.Tensor:
        """Velocity limits, (n,) float64 rad/s or m/s; ``inf`` where none is set."""
        return self._limits[1].clone()

    @property
    def qddlim(self) -> torch.Tensor:
        """Acceleration limits, (n,) float64 rad/s² or m/s²; ``inf`` where none is set."""
        return self._limits[2].clone()

    @property
    def radius(self) -> torch.Tensor:
        """Collision radius per link, (n,) float64 m."""
        return self._limits[3].clone()

    def config(self, name: str, *, dtype: torch.dtype = torch.float64) -> torch.Tensor:
        """A named configuration as a tensor.

        Args:
            name: Key of :attr:`configs`.
            dtype: dtype of the result, float32 or float64.

        Returns:
            Joint values, (n,) rad or m.
        """
        check_float_dtype(dtype, "dtype")
        if name not in self.configs:
            known = ", ".join(sorted(self.configs)) or "none"
            raise InputValueError(
                f"name: unknown configuration {name!r} of {self.name} (known: {known})"
            )
        return torch.tensor(self.configs[name], dtype=dtype)

    # ---------------------------------------------------------------- limits
    def within_limits(self, q: torch.Tensor, *, tol: float = 0.0) -> torch.Tensor:
        """Whether each configuration lies inside the joint limits.

        Args:
            q: Joint values, (..., n).
            tol: Slack allowed beyond each limit (rad or m).

        Returns:
            Bool tensor (...).
        """
        q = self._check_q(q, check=False)
        lim = self.qlim.to(dtype=q.dtype, device=q.device)
        return ((q >= lim[:, 0] - tol) & (q <= lim[:, 1] + tol)).all(dim=-1)

    def wrap_to_limits(self, q: torch.Tensor) -> torch.Tensor:
        """Wrap revolute angles by multiples of 2π into their limits where possible.

        The value in (−π, π] is taken where it fits the limits; otherwise the representative
        ``q + 2πk`` (|k| <= 3) inside the limits closest to (−π, π]. Values with no such
        representative are returned unchanged. Continuous joints are wrapped into (−π, π];
        prismatic joints are returned unchanged.

        Args:
            q: Joint values, (..., n).

        Returns:
            Wrapped joint values, (..., n); unchanged where no representative fits.
        """
        q = self._check_q(q, check=False)
        two_pi = 2.0 * math.pi
        lim = self.qlim.to(dtype=q.dtype, device=q.device)
        lo, hi = lim[:, 0], lim[:, 1]
        rev = torch.tensor(self.revolute, device=q.device)
        principal = q - two_pi * torch.floor((q + math.pi) / two_pi)  # [-pi, pi)
        principal = torch.where(principal <= -math.pi, principal + two_pi, principal)  # (-pi, pi]
        best = q
        found = torch.zeros_like(q, dtype=torch.bool)
        # candidates ordered by preference: principal value first, then by distance from it
        for k in (0, 1, -1, 2, -2, 3, -3):
            cand = principal + k * two_pi
            ok = (cand >= lo) & (cand <= hi) & ~found
            best = torch.where(ok, cand, best)
            found = found | ok
        return torch.where(rev, best, q)

    # --------------------------------------------------------------------- FK
    def _check_q(self, q: object, *, check: bool = True) -> torch.Tensor:
        t = as_float_tensor(q, "q", check=check)
        if t.dim() == 0 or t.shape[-1] != self.n:
            raise InputShapeError(
                f"q: expected shape (..., {self.n}) for {self.name} with {self.n} joints, "
                f"got {tuple(t.shape)}"
            )
        return t

    def fk(self, q: torch.Tensor, *, check: bool = True) -> torch.Tensor:
        """Forward kinematics of the tool: ``base @ A_1 ... A_n @ tool``.

        Args:
            q: Joint values, (..., n) rad or m, float32 or float64.
            check: Check q for NaN and Inf (skipped under ``torch.compile``).

        Returns:
            Tool poses in the world frame, (..., 4, 4), dtype and device of q. The batch is the
            broadcast of q's leading dimensions and those of batched parameters. One
            configuration on the CPU (constant parameters) is computed in float64 on Python
            floats and rounded to q's dtype, so float32 results can differ from those of the
            same q inside a batch by rounding (~1e-7).
        """
        chain = self._chain
        qc = self._check_q(q, check=False)
        if not (qc.requires_grad and torch.is_grad_enabled()):
            T = chain.floats_or_check("fk", qc, (*qc.shape[:-1], 4, 4), check=check)
            return chain.frames(qc, all_frames=False) if T is None else T
        scalar = chain.takes_scalar(qc)  # one configuration: checked on its floats
        if check and not scalar:
            check_finite(qc, "q")
        # the closed-form backward, except under torch.func / forward AD (plain ops there)
        if chain.constant and (is_compiling() or not recording()):
            return fk_closed_form_grad(chain, qc, scalar=scalar, check=check)
        return chain.frames(qc, all_frames=False)

    def fk_all(self, q: torch.Tensor, *, check: bool = True) -> torch.Tensor:
        """Forward kinematics of every link frame.

        Args:
            q: Joint values, (..., n) rad or m.
            check: Check q for NaN and Inf.

        Returns:
            (..., n + 1, 4, 4): index 0 is the base, index i is ``base @ A_1 ... A_i``; the tool
            is not applied. One configuration on the CPU without grad (constant parameters) is
            computed in float64 on Python floats and rounded to q's dtype.
        """
        chain = self._chain
        qc = self._check_q(q, check=False)
        shape = (*qc.shape[:-1], self.n + 1, 4, 4)
        frames = chain.floats_or_check("fk all", qc, shape, check=check)
        return chain.frames(qc, all_frames=True) if frames is None else frames

    def jacobian(
        self, q: torch.Tensor, *, frame: Literal["base", "tool"] = "base", check: bool = True
    ) -> torch.Tensor:
        """Geometric Jacobian of the tool point (see :func:`dhkin.jacobian.jacobian`).

        Args:
            q: Joint values, (..., n).
            frame: ``"base"`` (world frame of fk) or ``"tool"``.
            check: Check q for NaN and Inf.

        Returns:
            (..., 6, n), rows (v, w): m/s and rad/s per unit joint rate.
        """
        if frame not in ("base", "tool"):
            raise InputValueError(f"frame: expected 'base' or 'tool', got {frame!r}")
        qc = self._check_q(q, check=False)
        return _jacobian(self._chain, qc, tool_frame=frame == "tool", check=check)

    # ------------------------------------------------------------- variations
    def replace(self, **changes: Any) -> DHRobot:
        """The same robot with new parameters.

        Args:
            **changes: Any of

                - ``theta, d, a, alpha, offset``: (..., n) tensors (or sequences of n values);
                - ``qlim``: n entries, each ``(lower, upper)`` or ``None`` (continuous), or an
                  (n, 2) array or tensor in which a row ``(-inf, inf)`` means continuous (the
                  shape of :attr:`qlim`), rad or m;
                - ``qdlim``, ``qddlim``: n values, each positive or ``None`` (``inf`` also
                  means none, as in :attr:`qdlim`), rad/s or m/s and rad/s² or m/s²;
                - ``radius``: n collision radii >= 0, m;
                - ``base, tool, name, configs, convention``.

        Returns:
            A new :class:`DHRobot`; unchanged fields are shared.

        Raises:
            InputValueError: An unknown field.
            RobotTableError: A value the constructor would reject (named ``field[i]`` for
                joint ``i``, indices from 0), or not n of them.
        """
        robot_fields = {"base", "tool", "name", "configs", "convention"}
        unknown = set(changes) - robot_fields - set(_PARAMS) - set(_LIMITS)
        if unknown:
            raise InputValueError(
                f"replace: unknown field(s) {sorted(unknown)}; expected any of "
                f"{sorted(robot_fields | set(_PARAMS) | set(_LIMITS))}"
            )
        per_link: list[dict[str, Any]] = [{} for _ in self.links]
        for key in _LIMITS:
            if key in changes:
                for i, value in enumerate(_per_joint(key, changes[key], self.n)):
                    per_link[i][key] = value
        for key in _PARAMS:
            if key not in changes:
                continue
            val = changes[key]
            if not isinstance(val, torch.Tensor):
                val = torch.as_tensor(np.asarray(val, dtype=np.float64))
            if val.dim() == 0 or val.shape[-1] != self.n:
                raise RobotTableError(
                    f"{key}: expected shape (..., {self.n}), got {tuple(val.shape)}"
                )
            for i in range(self.n):
                per_link[i][key] = val[..., i]
        links = [
            _rebuild(link, kw, i) if kw else link
            for i, (link, kw) in enumerate(zip(self.links, per_link, strict=True))
        ]
        kwargs: dict[str, Any] = {
            "links": links,
            "convention": self.convention,
            "base": self.base,
            "tool": self.tool,
            "name": self.name,
            "configs": self.configs,
        }
        kwargs.update({k: v for k, v in changes.items() if k in robot_fields})
        return DHRobot(**kwargs)

    # ---------------------------------------------------------------- interop
    def to_yaml(self, *, description: str | None = None) -> str:
        """YAML table of this robot, read back unchanged by :func:`dhkin.load_robot`.

        See :func:`dhkin.robots.to_yaml`; :func:`dhkin.save_robot` writes it to a file.

        Args:
            description: Optional free text stored under ``description``.
        """
        from .robots._writer import to_yaml

        return to_yaml(self, description=description)

    def to_urdf(self) -> str:
        """URDF text of this robot (see :func:`dhkin.urdf.to_urdf`)."""
        from .urdf import to_urdf

        return to_urdf(self)

    def to_pk(
        self, *, dtype: torch.dtype | None = None, device: torch.device | str | None = None
    ) -> pytorch_kinematics.SerialChain:
        """A pytorch-kinematics ``SerialChain`` of this robot (see :func:`dhkin.urdf.to_pk`).

        Args:
            dtype: dtype of the chain (pytorch-kinematics' default, float32, if None).
            device: Device of the chain.
        """
        from .urdf import to_pk

        return to_pk(self, dtype=dtype, device=device)

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        """Pickle the table, not the generated FK programs (rebuilt on load)."""
        args = (self.links, self.convention, self.base, self.tool, self.name, dict(self.configs))
        return (DHRobot, args)

    def __repr__(self) -> str:
        kinds = "".join("R" if r else "P" for r in self.revolute)
        return (
            f"DHRobot(name={self.name!r}, n={self.n}, joints={kinds}, "
            f"convention={self.convention!r})"
        )


def _per_joint(key: str, value: object, n: int) -> list[Any]:
    """The n per-joint values of a ``replace`` limit field, ``inf`` read as "none"."""
    if isinstance(value, torch.Tensor):
        value = value.detach().cpu().double().numpy()
    if isinstance(value, np.ndarray):
        value = value.tolist()
    want = "(n, 2) values or n pairs (lower, upper) / None" if key == "qlim" else "n values"
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or len(value) != n:
        got = f"{len(value)} entries" if isinstance(value, Sequence) else repr(value)
        raise RobotTableError(f"{key}: expected {want} with n = {n}, got {got}")
    out: list[Any] = []
    for v in value:
        if key == "qlim" and isinstance(v, Sequence) and len(v) == 2:
            lo, hi = v
            if lo == -math.inf and hi == math.inf:
                v = None
        elif key in ("qdlim", "qddlim") and v == math.inf:
            v = None
        out.append(v)
    return out


def _rebuild(link: Link, changes: dict[str, Any], index: int) -> Link:
    cls = Revolute if link.revolute else Prismatic
    kw: dict[str, Any] = {
        "theta": link.theta,
        "d": link.d,
        "a": link.a,
        "alpha": link.alpha,
        "offset": link.offset,
        "qlim": link.qlim,
        "qdlim": link.qdlim,
        "qddlim": link.qddlim,
        "radius": link.radius,
        "name": link.name,
    }
    kw.update(changes)
    try:
        return cls(**kw)
    except RobotTableError as exc:  # the constructor names the field: add the joint
        field_name, _, rest = str(exc).partition(": ")
        raise RobotTableError(f"{field_name}[{index}]: {rest}") from exc
