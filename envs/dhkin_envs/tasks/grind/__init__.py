"""The grinding task of ``dhkin/Grind-v0``, one concept per module.

- :mod:`.profile`: the target profile from A to B (line or convex arc) and the workpiece solid;
- :mod:`.draw`: drawing a workpiece the tool can follow (IK along the path, capsules clear);
- :mod:`.tool`: the shank and disc;
- :mod:`.collision`: clearance of the link and shank capsules from the workpiece;
- :mod:`.material`: the 2 mm layer's height field and the disc's cut;
- :mod:`.reference`: the offset profile at constant speed (what the resolved-rate controller
  follows);
- :mod:`.task`: :class:`GrindTask`, the rules over NumPy and torch.
"""

from __future__ import annotations

from .profile import Profile as Profile
from .task import OBS_LAYOUT as OBS_LAYOUT
from .task import GrindState as GrindState
from .task import GrindTask as GrindTask

__all__ = ["OBS_LAYOUT", "GrindState", "GrindTask", "Profile"]
