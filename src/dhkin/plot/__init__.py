"""Pictures of robots, trajectories and results (matplotlib, imported lazily inside functions)."""

from .arm import is_planar as is_planar
from .arm import plot_arm as plot_arm
from .trajectory import plot_cartesian_trajectory as plot_cartesian_trajectory
from .trajectory import plot_joint_trajectory as plot_joint_trajectory
from .workspace import plot_workspace as plot_workspace
from .workspace import sample_workspace as sample_workspace

__all__ = [
    "is_planar",
    "plot_arm",
    "plot_cartesian_trajectory",
    "plot_joint_trajectory",
    "plot_workspace",
    "sample_workspace",
]
