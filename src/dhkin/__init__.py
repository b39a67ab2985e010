"""dhkin: batched, differentiable robot kinematics in PyTorch on the D-H convention.

The spatial math, D-H robots, FK, Jacobians, IK, trajectories and planning of a robotics
course, batched over any leading shape and differentiable in the joints and the D-H table.
"""

from . import ik as ik
from . import jacobian as jacobian
from . import planning as planning
from . import trajectory as trajectory
from . import urdf as urdf
from .dh import Convention as Convention
from .dh import DHRobot as DHRobot
from .errors import DHKinError as DHKinError
from .errors import InputDTypeError as InputDTypeError
from .errors import InputShapeError as InputShapeError
from .errors import InputValueError as InputValueError
from .errors import NoClosedFormError as NoClosedFormError
from .errors import RobotTableError as RobotTableError
from .errors import UnknownRobotError as UnknownRobotError
from .links import Link as Link
from .links import Param as Param
from .links import Prismatic as Prismatic
from .links import Revolute as Revolute
from .robots import list_robots as list_robots
from .robots import load_robot as load_robot
from .robots import save_robot as save_robot
from .rotation import EULER_SEQUENCES as EULER_SEQUENCES
from .rotation import axis_angle_to_matrix as axis_angle_to_matrix
from .rotation import direction_cosines as direction_cosines
from .rotation import euler_to_matrix as euler_to_matrix
from .rotation import euler_to_quat_wxyz as euler_to_quat_wxyz
from .rotation import geodesic_angle as geodesic_angle
from .rotation import is_rotation as is_rotation
from .rotation import matrix_to_axis_angle as matrix_to_axis_angle
from .rotation import matrix_to_euler as matrix_to_euler
from .rotation import matrix_to_quat_wxyz as matrix_to_quat_wxyz
from .rotation import matrix_to_rotvec as matrix_to_rotvec
from .rotation import orthonormalize as orthonormalize
from .rotation import quat_wxyz_conjugate as quat_wxyz_conjugate
from .rotation import quat_wxyz_multiply as quat_wxyz_multiply
from .rotation import quat_wxyz_to_euler as quat_wxyz_to_euler
from .rotation import quat_wxyz_to_matrix as quat_wxyz_to_matrix
from .rotation import quat_wxyz_to_rotvec as quat_wxyz_to_rotvec
from .rotation import rot2 as rot2
from .rotation import rotation_angle as rotation_angle
from .rotation import rotvec_to_matrix as rotvec_to_matrix
from .rotation import rotvec_to_quat_wxyz as rotvec_to_quat_wxyz
from .rotation import rotx as rotx
from .rotation import roty as roty
from .rotation import rotz as rotz
from .rotation import skew as skew
from .rotation import vee as vee
from .transform import PointAcceleration as PointAcceleration
from .transform import compose as compose
from .transform import from_homogeneous as from_homogeneous
from .transform import is_transform as is_transform
from .transform import make_transform as make_transform
from .transform import point_acceleration as point_acceleration
from .transform import point_velocity as point_velocity
from .transform import rotation_transform as rotation_transform
from .transform import to_homogeneous as to_homogeneous
from .transform import transform_directions as transform_directions
from .transform import transform_inverse as transform_inverse
from .transform import transform_points as transform_points
from .transform import transform_rotation as transform_rotation
from .transform import transform_translation as transform_translation
from .transform import translation as translation
from .transform import trotx as trotx
from .transform import troty as troty
from .transform import trotz as trotz
from .velocity import Which as Which
from .velocity import condition_number as condition_number
from .velocity import damped_least_squares as damped_least_squares
from .velocity import is_singular as is_singular
from .velocity import manipulability as manipulability
from .velocity import resolved_rate as resolved_rate
from .velocity import select_rows as select_rows
from .velocity import singular_values as singular_values
from .velocity import tool_twist as tool_twist

__version__ = "0.1.0"

__all__ = [
    "EULER_SEQUENCES",
    "Convention",
    "DHKinError",
    "DHRobot",
    "InputDTypeError",
    "InputShapeError",
    "InputValueError",
    "Link",
    "NoClosedFormError",
    "Param",
    "PointAcceleration",
    "Prismatic",
    "Revolute",
    "RobotTableError",
    "UnknownRobotError",
    "Which",
    "axis_angle_to_matrix",
    "compose",
    "condition_number",
    "damped_least_squares",
    "direction_cosines",
    "euler_to_matrix",
    "euler_to_quat_wxyz",
    "from_homogeneous",
    "geodesic_angle",
    "ik",
    "is_rotation",
    "is_singular",
    "is_transform",
    "jacobian",
    "list_robots",
    "load_robot",
    "make_transform",
    "manipulability",
    "matrix_to_axis_angle",
    "matrix_to_euler",
    "matrix_to_quat_wxyz",
    "matrix_to_rotvec",
    "orthonormalize",
    "planning",
    "point_acceleration",
    "point_velocity",
    "quat_wxyz_conjugate",
    "quat_wxyz_multiply",
    "quat_wxyz_to_euler",
    "quat_wxyz_to_matrix",
    "quat_wxyz_to_rotvec",
    "resolved_rate",
    "rot2",
    "rotation_angle",
    "rotation_transform",
    "rotvec_to_matrix",
    "rotvec_to_quat_wxyz",
    "rotx",
    "roty",
    "rotz",
    "save_robot",
    "select_rows",
    "singular_values",
    "skew",
    "to_homogeneous",
    "tool_twist",
    "trajectory",
    "transform_directions",
    "transform_inverse",
    "transform_points",
    "transform_rotation",
    "transform_translation",
    "translation",
    "trotx",
    "troty",
    "trotz",
    "urdf",
    "vee",
]
