# Three-link planar arm: a = 0.4, 0.3, 0.2 m, all axes parallel (motion in the base x-y plane).
# qdlim, qddlim and radius are nominal values for simulation, not data of a real machine.
name: planar3r
convention: standard
description: Three-link planar arm, a = 0.4, 0.3, 0.2 m.
units: {length: m, angle: rad}
links:
  - {type: revolute, theta: 0.0, d: 0.0, a: 0.4, alpha: 0.0, offset: 0.0,
     qlim: [-3.141592653589793, 3.141592653589793], qdlim: 3.0, qddlim: 10.0, radius: 0.03,
     name: shoulder}
  - {type: revolute, theta: 0.0, d: 0.0, a: 0.3, alpha: 0.0, offset: 0.0,
     qlim: [-3.141592653589793, 3.141592653589793], qdlim: 3.0, qddlim: 10.0, radius: 0.025,
     name: elbow}
  - {type: revolute, theta: 0.0, d: 0.0, a: 0.2, alpha: 0.0, offset: 0.0,
     qlim: [-3.141592653589793, 3.141592653589793], qdlim: 4.0, qddlim: 15.0, radius: 0.02,
     name: wrist}
configs:
  zero: [0.0, 0.0, 0.0]                                         # stretched along x
  up: [1.5707963267948966, 0.0, 0.0]                            # stretched along y
  bent: [0.5235987755982988, 1.0471975511965976, -0.7853981633974483]   # 30, 60, -45 deg
