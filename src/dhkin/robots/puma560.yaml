# PUMA 560, exactly as the seed course tabulates it (standard D-H, millimetres and degrees).
# The joint variable is theta itself: the theta column and all offsets are 0, and the theta
# column printed in the course (90, 0, 90, 0, 0, 0 deg) is the named configuration `shown`.
# There is no pedestal (d1 = 0); compare puma560_corke, which follows Robotics Toolbox.
# qdlim, qddlim and radius are nominal values for simulation, not manufacturer data.
name: puma560
convention: standard
description: PUMA 560, seed course D-H table (no pedestal).
units: {length: mm, angle: deg}
links:
  - {type: revolute, theta: 0.0, d: 0.0, a: 0.0, alpha: -90.0, offset: 0.0,
     qlim: [-160.0, 160.0], qdlim: 180.0, qddlim: 500.0, radius: 100.0, name: waist}
  - {type: revolute, theta: 0.0, d: 149.09, a: 431.8, alpha: 0.0, offset: 0.0,
     qlim: [-225.0, 45.0], qdlim: 180.0, qddlim: 500.0, radius: 80.0, name: shoulder}
  - {type: revolute, theta: 0.0, d: 0.0, a: 0.0, alpha: 90.0, offset: 0.0,
     qlim: [-45.0, 225.0], qdlim: 180.0, qddlim: 500.0, radius: 60.0, name: elbow}
  - {type: revolute, theta: 0.0, d: 433.07, a: 0.0, alpha: -90.0, offset: 0.0,
     qlim: [-110.0, 170.0], qdlim: 300.0, qddlim: 1000.0, radius: 50.0, name: wrist_roll}
  - {type: revolute, theta: 0.0, d: 0.0, a: 0.0, alpha: 90.0, offset: 0.0,
     qlim: [-100.0, 100.0], qdlim: 300.0, qddlim: 1000.0, radius: 40.0, name: wrist_bend}
  - {type: revolute, theta: 0.0, d: 56.25, a: 0.0, alpha: 0.0, offset: 0.0,
     qlim: [-266.0, 266.0], qdlim: 300.0, qddlim: 1000.0, radius: 30.0, name: flange}
configs:
  qz: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  shown: [90.0, 0.0, 90.0, 0.0, 0.0, 0.0]     # the theta column of the course's table
