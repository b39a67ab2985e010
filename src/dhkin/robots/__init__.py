"""Robot tables: YAML files of D-H parameters, and the built-in robots that ship with dhkin.

:func:`load_robot` reads a built-in table by name (see :func:`list_robots`) or any YAML file by
path, and returns a :class:`~dhkin.DHRobot` in SI units and radians. The parameters ``theta``,
``d``, ``a`` and ``alpha`` are defined in :mod:`dhkin.links`.

Table format (read with ``yaml.safe_load``; every key is checked, unknown keys are errors)::

    name: my_arm                      # required, non-empty string
    convention: standard              # required: standard | modified (Craig)
    description: free text            # optional string, not used
    units: {length: mm, angle: deg}   # optional: length m (default) | mm, angle rad (default) | deg
    base: {xyz: [0.0, 0.0, 100.0], rpy: [0.0, 0.0, 90.0]}   # optional, see below
    tool: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 56.25], [0, 0, 0, 1]]  # optional, see below
    links:                            # required, base to tool, at least one
      - type: revolute                # revolute | prismatic
        theta: 0.0                    # angle unit
        d: 0.0                        # length unit
        a: 431.8                      # length unit
        alpha: -90.0                  # angle unit
        offset: 0.0                   # angle unit (revolute) or length unit (prismatic)
        qlim: [-160.0, 160.0]         # [lower, upper], lower < upper; null = continuous joint
        qdlim: 180.0                  # |velocity| limit per second, > 0, or null
        qddlim: 500.0                 # |acceleration| limit per second squared, > 0, or null
        radius: 80.0                  # collision capsule radius, >= 0, length unit
        name: waist                   # optional joint name (unique); default q1, q2, ...
    configs:                          # optional named configurations, n values each
      qz: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]

Every link key except ``name`` is required (write ``null`` for "none"), so a table states its
continuous joints and missing limits on purpose. Configurations are not checked against the
limits (Robotics Toolbox's Panda ``qz``, kept in ``panda``, lies outside joint 4's range).

Units. ``units`` applies to the whole file and everything is converted on load:

- lengths: ``d``, ``a``, ``radius``, base and tool translations, and for prismatic joints
  ``offset``, ``qlim``, ``qdlim``, ``qddlim`` and configuration values;
- angles: ``theta``, ``alpha``, base and tool ``rpy``, and for revolute joints ``offset``,
  ``qlim``, ``qdlim``, ``qddlim`` and configuration values.

Millimetres are divided by 1000 and degrees converted with :func:`math.radians`, so 180 deg is
exactly ``math.pi``. In radian tables write π as ``3.141592653589793`` for an exact limit.

Base and tool. Either a 4x4 homogeneous matrix (list of four rows; the rotation must be
orthonormal with determinant +1 to 1e-6, the last row ``[0, 0, 0, 1]``, the translation column in
the length unit), or the URDF-style compact form ``{xyz: [x, y, z], rpy: [roll, pitch, yaw]}``
(either key may be left out and defaults to zeros) meaning ``T = Trans(xyz) Rz(yaw) Ry(pitch)
Rx(roll)``: roll about x, then pitch about y, then yaw about z, all about the fixed axes.

Numbers. Integers and floats are accepted, booleans and strings are not. A quoted number
(``'400.0'``) is a string and is rejected as one. PyYAML (YAML 1.1) reads an exponent without a
decimal point or without a sign as a string (``1e-4``, ``1.0e4``); such strings are rejected with
a message asking for ``1.0e-4`` or ``1.0e+4``.

Keys. Each key appears once per mapping: a repeated key (``alpha: 0.0, alpha: 90.0``, which
plain PyYAML reads as the last value) is an error naming the file, the link and the key.

Writing. :func:`save_robot` (or :meth:`DHRobot.to_yaml <dhkin.DHRobot.to_yaml>` for the text)
writes a robot in this format, in metres and radians with every float64 value exact, so that
:func:`load_robot` reads back the same robot.

Errors. A malformed table raises :class:`~dhkin.errors.RobotTableError` whose message starts with
the file, then the link (``links[2] (joint 3)``, indices from 0) where there is one, the field, and
what was expected. An unknown built-in name raises :class:`~dhkin.errors.UnknownRobotError` listing
the known names.
"""

from __future__ import annotations

from ._loader import list_robots as list_robots
from ._loader import load_robot as load_robot
from ._loader import robot_from_dict as robot_from_dict
from ._loader import robot_path as robot_path
from ._writer import robot_to_dict as robot_to_dict
from ._writer import save_robot as save_robot
from ._writer import to_yaml as to_yaml

__all__ = [
    "list_robots",
    "load_robot",
    "robot_from_dict",
    "robot_path",
    "robot_to_dict",
    "save_robot",
    "to_yaml",
]
