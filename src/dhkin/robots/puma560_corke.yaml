# PUMA 560 as Robotics Toolbox for Python 1.5 models it (rtb.models.DH.Puma560()), with the
# pedestal: d1 = 26.45 in = 0.67183 m from the mounting surface to the shoulder axis.
# Kinematics from Corke & Armstrong-Helouvry, "A search for consensus among model parameters
# reported for the PUMA 560 robot", ICRA 1994; joint limits from Wang & Chen, IEEE T-RA 7(4), 1991.
# Named configurations as rtb: qz zero ('L' shape), qr ready (vertical), qs stretched along x,
# qn nominal non-singular. qdlim, qddlim and radius are nominal values, not from rtb.
name: puma560_corke
convention: standard
description: PUMA 560 with pedestal, as Robotics Toolbox for Python's Puma560.
units: {length: m, angle: deg}
links:
  - {type: revolute, theta: 0.0, d: 0.67183, a: 0.0, alpha: 90.0, offset: 0.0,
     qlim: [-160.0, 160.0], qdlim: 180.0, qddlim: 500.0, radius: 0.1, name: waist}
  - {type: revolute, theta: 0.0, d: 0.0, a: 0.4318, alpha: 0.0, offset: 0.0,
     qlim: [-45.0, 225.0], qdlim: 180.0, qddlim: 500.0, radius: 0.08, name: shoulder}
  - {type: revolute, theta: 0.0, d: 0.15005, a: 0.0203, alpha: -90.0, offset: 0.0,
     qlim: [-225.0, 45.0], qdlim: 180.0, qddlim: 500.0, radius: 0.06, name: elbow}
  - {type: revolute, theta: 0.0, d: 0.4318, a: 0.0, alpha: 90.0, offset: 0.0,
     qlim: [-110.0, 170.0], qdlim: 300.0, qddlim: 1000.0, radius: 0.05, name: wrist_roll}
  - {type: revolute, theta: 0.0, d: 0.0, a: 0.0, alpha: -90.0, offset: 0.0,
     qlim: [-100.0, 100.0], qdlim: 300.0, qddlim: 1000.0, radius: 0.04, name: wrist_bend}
  - {type: revolute, theta: 0.0, d: 0.0, a: 0.0, alpha: 0.0, offset: 0.0,
     qlim: [-266.0, 266.0], qdlim: 300.0, qddlim: 1000.0, radius: 0.03, name: flange}
configs:
  qz: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  qr: [0.0, 90.0, -90.0, 0.0, 0.0, 0.0]
  qs: [0.0, 0.0, -90.0, 0.0, 0.0, 0.0]
  qn: [0.0, 45.0, -180.0, 0.0, 45.0, 0.0]
