# Franka Emika Panda in modified (Craig) D-H, as Robotics Toolbox for Python 1.5's
# rtb.models.DH.Panda() (and Franka's published kinematics): flange d7 = 0.107 m, and the tool
# frame of the hand, 0.103 m along z and rotated -45 deg about z (rtb: transl(0, 0, 0.103) @
# trotz(-pi/4)). Link i stores a_{i-1} and alpha_{i-1}.
# qlim as rtb; qdlim and qddlim are Franka's published joint limits (rad/s, rad/s^2);
# radius is a nominal collision capsule.
name: panda
convention: modified
description: Franka Emika Panda (modified D-H) with the hand's tool frame.
units: {length: m, angle: rad}
tool: {xyz: [0.0, 0.0, 0.103], rpy: [0.0, 0.0, -0.7853981633974483]}
links:
  - {type: revolute, theta: 0.0, d: 0.333, a: 0.0, alpha: 0.0, offset: 0.0,
     qlim: [-2.8973, 2.8973], qdlim: 2.175, qddlim: 15.0, radius: 0.08, name: panda_joint1}
  - {type: revolute, theta: 0.0, d: 0.0, a: 0.0, alpha: -1.5707963267948966, offset: 0.0,
     qlim: [-1.7628, 1.7628], qdlim: 2.175, qddlim: 7.5, radius: 0.08, name: panda_joint2}
  - {type: revolute, theta: 0.0, d: 0.316, a: 0.0, alpha: 1.5707963267948966, offset: 0.0,
     qlim: [-2.8973, 2.8973], qdlim: 2.175, qddlim: 10.0, radius: 0.07, name: panda_joint3}
  - {type: revolute, theta: 0.0, d: 0.0, a: 0.0825, alpha: 1.5707963267948966, offset: 0.0,
     qlim: [-3.0718, -0.0698], qdlim: 2.175, qddlim: 12.5, radius: 0.07, name: panda_joint4}
  - {type: revolute, theta: 0.0, d: 0.384, a: -0.0825, alpha: -1.5707963267948966, offset: 0.0,
     qlim: [-2.8973, 2.8973], qdlim: 2.61, qddlim: 15.0, radius: 0.06, name: panda_joint5}
  - {type: revolute, theta: 0.0, d: 0.0, a: 0.0, alpha: 1.5707963267948966, offset: 0.0,
     qlim: [-0.0175, 3.7525], qdlim: 2.61, qddlim: 20.0, radius: 0.06, name: panda_joint6}
  - {type: revolute, theta: 0.0, d: 0.107, a: 0.088, alpha: 1.5707963267948966, offset: 0.0,
     qlim: [-2.8973, 2.8973], qdlim: 2.61, qddlim: 20.0, radius: 0.05, name: panda_joint7}
configs:
  qz: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]      # as rtb; joint 4 is outside its limits here
  qr: [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.7853981633974483]
