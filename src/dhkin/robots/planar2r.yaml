# Two-link planar arm of the seed course (the grinding arm): a1 = a2 = 0.5 m, both axes
# parallel (alpha = 0), so the arm moves in the x-y plane of the base frame.
# qdlim, qddlim and radius are nominal values for simulation, not data of a real machine.
name: planar2r
convention: standard
description: Seed course two-link planar grinding arm, a1 = a2 = 0.5 m.
units: {length: m, angle: rad}
links:
  - {type: revolute, theta: 0.0, d: 0.0, a: 0.5, alpha: 0.0, offset: 0.0,
     qlim: [-3.141592653589793, 3.141592653589793], qdlim: 3.0, qddlim: 10.0, radius: 0.03,
     name: shoulder}
  - {type: revolute, theta: 0.0, d: 0.0, a: 0.5, alpha: 0.0, offset: 0.0,
     qlim: [-3.141592653589793, 3.141592653589793], qdlim: 3.0, qddlim: 10.0, radius: 0.03,
     name: elbow}
configs:
  zero: [0.0, 0.0]                                  # stretched along x
  up: [1.5707963267948966, 0.0]                     # stretched along y
  bent: [0.7853981633974483, 1.5707963267948966]    # elbow at a right angle
