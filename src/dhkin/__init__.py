"""dhkin: batched, differentiable robot kinematics in PyTorch on the Denavit-Hartenberg convention."""

from .dh import DHRobot as DHRobot
from .errors import DHKinError as DHKinError
from .links import Link as Link
from .links import Prismatic as Prismatic
from .links import Revolute as Revolute

__version__ = "0.1.0"
