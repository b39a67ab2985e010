# Stanford arm (Scheinman), as Robotics Toolbox for Python 1.5's rtb.models.DH.Stanford():
# standard D-H, joint 3 prismatic (theta3 = -90 deg, a3 = 0.0203 m, stroke 12 in to 50 in).
# qdlim, qddlim and radius are nominal values for simulation.
name: stanford
convention: standard
description: Stanford arm with one prismatic joint, as Robotics Toolbox for Python's Stanford.
units: {length: m, angle: deg}
links:
  - {type: revolute, theta: 0.0, d: 0.412, a: 0.0, alpha: -90.0, offset: 0.0,
     qlim: [-170.0, 170.0], qdlim: 90.0, qddlim: 300.0, radius: 0.08}
  - {type: revolute, theta: 0.0, d: 0.154, a: 0.0, alpha: 90.0, offset: 0.0,
     qlim: [-170.0, 170.0], qdlim: 90.0, qddlim: 300.0, radius: 0.07}
  - {type: prismatic, theta: -90.0, d: 0.0, a: 0.0203, alpha: 0.0, offset: 0.0,
     qlim: [0.3048, 1.27], qdlim: 0.5, qddlim: 2.0, radius: 0.05}
  - {type: revolute, theta: 0.0, d: 0.0, a: 0.0, alpha: -90.0, offset: 0.0,
     qlim: [-170.0, 170.0], qdlim: 180.0, qddlim: 600.0, radius: 0.04}
  - {type: revolute, theta: 0.0, d: 0.0, a: 0.0, alpha: 90.0, offset: 0.0,
     qlim: [-90.0, 90.0], qdlim: 180.0, qddlim: 600.0, radius: 0.04}
  - {type: revolute, theta: 0.0, d: 0.0, a: 0.0, alpha: 0.0, offset: 0.0,
     qlim: [-170.0, 170.0], qdlim: 180.0, qddlim: 600.0, radius: 0.03}
configs:
  qz: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]          # as rtb; the prismatic joint is below its limit
  retracted: [0.0, 0.0, 0.3048, 0.0, 0.0, 0.0]
