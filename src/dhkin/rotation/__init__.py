"""Rotations in 3-D (and 2-D): basic rotations, Euler/Cardan angles, axis-angle, quaternions.

One module per concept: :mod:`~dhkin.rotation.basic` (basic rotations, direction cosines,
angles between rotations), :mod:`~dhkin.rotation.euler`, :mod:`~dhkin.rotation.axis_angle` and
:mod:`~dhkin.rotation.quaternion`; every public name is re-exported here.

Every function is a pure tensor function, batched over arbitrary leading dimensions ``(...)``
that broadcast NumPy-style; outputs follow the dtype and device of the (first) tensor input.
Angles are in radians. A rotation matrix ``R`` (..., 3, 3) maps coordinates in the rotated
(body) frame to coordinates in the reference frame: ``p_ref = R @ p_body``.

Conventions:

- **Euler and Cardan (Tait-Bryan) angles** follow ``scipy.spatial.transform.Rotation``: ``seq``
  is three letters, upper case for intrinsic rotations (about the axes of the moving frame,
  ``"ZYZ"``: ``R = Rz(a) @ Ry(b) @ Rz(c)``) and lower case for extrinsic rotations (about the
  fixed axes, ``"zyz"``: ``R = Rz(c) @ Ry(b) @ Rz(a)``). All 12 axis sequences are accepted in
  both cases (:data:`EULER_SEQUENCES`).
- **Quaternions** are stored scalar first, ``(w, x, y, z)``, which the ``_wxyz`` in the names
  says. Quaternions returned by conversions have the canonical sign ``w >= 0`` (and, when
  ``w == 0``, the first nonzero of ``x, y, z`` positive).
- **Rotation vectors** are ``angle * unit_axis`` with the angle in radians; logarithms return
  angles in ``[0, pi]``.

Special points (angle 0 and pi, gimbal lock, the identity for :func:`geodesic_angle`) have
finite gradients by construction: every branch that is not taken is fed safe values
("safe ``where``"), and series expansions replace ``0 / 0`` forms near angle 0.

Input dtype and shape are always validated. The conversions also take a keyword ``check``
(default True) that adds NaN/Inf value checks (skipped under ``torch.compile``); pass
``check=False`` in hot loops. The predicate :func:`is_rotation` never checks values.
"""

from .axis_angle import axis_angle_to_matrix as axis_angle_to_matrix
from .axis_angle import matrix_to_axis_angle as matrix_to_axis_angle
from .axis_angle import matrix_to_rotvec as matrix_to_rotvec
from .axis_angle import quat_wxyz_to_rotvec as quat_wxyz_to_rotvec
from .axis_angle import rotvec_to_matrix as rotvec_to_matrix
from .axis_angle import rotvec_to_quat_wxyz as rotvec_to_quat_wxyz
from .basic import direction_cosines as direction_cosines
from .basic import geodesic_angle as geodesic_angle
from .basic import is_rotation as is_rotation
from .basic import orthonormalize as orthonormalize
from .basic import rot2 as rot2
from .basic import rotation_angle as rotation_angle
from .basic import rotx as rotx
from .basic import roty as roty
from .basic import rotz as rotz
from .basic import skew as skew
from .basic import vee as vee
from .euler import EULER_SEQUENCES as EULER_SEQUENCES
from .euler import euler_to_matrix as euler_to_matrix
from .euler import euler_to_quat_wxyz as euler_to_quat_wxyz
from .euler import matrix_to_euler as matrix_to_euler
from .euler import quat_wxyz_to_euler as quat_wxyz_to_euler
from .quaternion import matrix_to_quat_wxyz as matrix_to_quat_wxyz
from .quaternion import quat_wxyz_conjugate as quat_wxyz_conjugate
from .quaternion import quat_wxyz_multiply as quat_wxyz_multiply
from .quaternion import quat_wxyz_to_matrix as quat_wxyz_to_matrix

__all__ = [
    "EULER_SEQUENCES",
    "axis_angle_to_matrix",
    "direction_cosines",
    "euler_to_matrix",
    "euler_to_quat_wxyz",
    "geodesic_angle",
    "is_rotation",
    "matrix_to_axis_angle",
    "matrix_to_euler",
    "matrix_to_quat_wxyz",
    "matrix_to_rotvec",
    "orthonormalize",
    "quat_wxyz_conjugate",
    "quat_wxyz_multiply",
    "quat_wxyz_to_euler",
    "quat_wxyz_to_matrix",
    "quat_wxyz_to_rotvec",
    "rot2",
    "rotation_angle",
    "rotvec_to_matrix",
    "rotvec_to_quat_wxyz",
    "rotx",
    "roty",
    "rotz",
    "skew",
    "vee",
]
