# Adept Cobra 600-like SCARA, as Robotics Toolbox for Python 1.5's rtb.models.DH.Cobra600():
# standard D-H, a1 = 0.325 m, a2 = 0.275 m, column height d1 = 0.387 m; alpha2 = 180 deg turns
# z down, so the prismatic joint 3 (stroke 0.21 m) moves the quill down; joint 4 is a
# continuous tool roll. Joint ranges as rtb (the real Cobra s600 allows wider ones);
# qdlim, qddlim and radius are nominal values for simulation.
name: scara
convention: standard
description: Adept Cobra 600-like SCARA (RRPR), as Robotics Toolbox for Python's Cobra600.
units: {length: m, angle: deg}
links:
  - {type: revolute, theta: 0.0, d: 0.387, a: 0.325, alpha: 0.0, offset: 0.0,
     qlim: [-50.0, 50.0], qdlim: 360.0, qddlim: 1500.0, radius: 0.06, name: shoulder}
  - {type: revolute, theta: 0.0, d: 0.0, a: 0.275, alpha: 180.0, offset: 0.0,
     qlim: [-88.0, 88.0], qdlim: 360.0, qddlim: 1500.0, radius: 0.05, name: elbow}
  - {type: prismatic, theta: 0.0, d: 0.0, a: 0.0, alpha: 0.0, offset: 0.0,
     qlim: [0.0, 0.21], qdlim: 1.0, qddlim: 5.0, radius: 0.02, name: quill}
  - {type: revolute, theta: 0.0, d: 0.0, a: 0.0, alpha: 0.0, offset: 0.0,
     qlim: null, qdlim: 720.0, qddlim: 3000.0, radius: 0.02, name: roll}
configs:
  qz: [0.0, 0.0, 0.0, 0.0]
  mid: [0.0, 45.0, 0.1, 0.0]
