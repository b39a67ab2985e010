# The seed course's planar 2R as built, not as drawn: the upper arm 2 cm longer (a1 = 0.52 m)
# and the forearm 1.5 cm shorter (a2 = 0.485 m) than the nominal table (planar2r). The model-
# error comparison (planar_reach_model_error.yaml) acts in this arm while the IK controllers
# keep the nominal table, or calibrate it on measured poses.
name: planar2r_miscalibrated
convention: standard
description: planar2r with a1 +2 cm and a2 -1.5 cm (a miscalibrated build).
units: {length: m, angle: rad}
links:
  - {type: revolute, theta: 0.0, d: 0.0, a: 0.52, alpha: 0.0, offset: 0.0,
     qlim: [-3.141592653589793, 3.141592653589793], qdlim: 3.0, qddlim: 10.0, radius: 0.03,
     name: shoulder}
  - {type: revolute, theta: 0.0, d: 0.0, a: 0.485, alpha: 0.0, offset: 0.0,
     qlim: [-3.141592653589793, 3.141592653589793], qdlim: 3.0, qddlim: 10.0, radius: 0.03,
     name: elbow}
