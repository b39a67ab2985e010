# Universal Robots UR5 (CB-series), the manufacturer's D-H table: Universal Robots, "DH
# parameters for calculations of kinematics and dynamics",
# https://www.universal-robots.com/articles/ur/application-installation/dh-parameters-for-calculations-of-kinematics-and-dynamics/
# d1 = 0.089159 m as published there; Robotics Toolbox for Python 1.5's rtb.models.DH.UR5()
# uses d1 = 0.089459, so the two differ by 0.3 mm along the base z axis.
# Limits +-360 deg on every joint; qdlim 180 deg/s as in the UR5 data sheet; qddlim and radius
# are nominal values. Configurations qz (zero) and qr (rtb's ready pose).
name: ur5
convention: standard
description: Universal Robots UR5, manufacturer's D-H parameters.
units: {length: m, angle: deg}
links:
  - {type: revolute, theta: 0.0, d: 0.089159, a: 0.0, alpha: 90.0, offset: 0.0,
     qlim: [-360.0, 360.0], qdlim: 180.0, qddlim: 800.0, radius: 0.075, name: shoulder_pan}
  - {type: revolute, theta: 0.0, d: 0.0, a: -0.425, alpha: 0.0, offset: 0.0,
     qlim: [-360.0, 360.0], qdlim: 180.0, qddlim: 800.0, radius: 0.06, name: shoulder_lift}
  - {type: revolute, theta: 0.0, d: 0.0, a: -0.39225, alpha: 0.0, offset: 0.0,
     qlim: [-360.0, 360.0], qdlim: 180.0, qddlim: 800.0, radius: 0.05, name: elbow}
  - {type: revolute, theta: 0.0, d: 0.10915, a: 0.0, alpha: 90.0, offset: 0.0,
     qlim: [-360.0, 360.0], qdlim: 180.0, qddlim: 800.0, radius: 0.045, name: wrist_1}
  - {type: revolute, theta: 0.0, d: 0.09465, a: 0.0, alpha: -90.0, offset: 0.0,
     qlim: [-360.0, 360.0], qdlim: 180.0, qddlim: 800.0, radius: 0.045, name: wrist_2}
  - {type: revolute, theta: 0.0, d: 0.0823, a: 0.0, alpha: 0.0, offset: 0.0,
     qlim: [-360.0, 360.0], qdlim: 180.0, qddlim: 800.0, radius: 0.045, name: wrist_3}
configs:
  qz: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  qr: [180.0, 0.0, 0.0, 0.0, 90.0, 0.0]
