# What an uncalibrated model costs: the env's arm is planar2r_miscalibrated.yaml (a1 +2 cm,
# a2 -1.5 cm) while the IK controllers model the nominal planar2r table; "calibrated" fits the
# nominal a and d to 20 tool poses measured on the real arm first (docs/ik.md's calibration).
# The PPO policy closes the loop on the observed tool position, and was trained on the nominal
# arm. Train first: dhkin train configs/train/planar_reach_ppo.yaml
env_id: dhkin/PlanarReach-v0
env_kwargs: {robot: configs/compare/planar2r_miscalibrated.yaml}
model_robot: planar2r
episodes: 500
seed: 3000000000
thresholds: [0.01, 0.001]
gif: false
methods:
  ppo: {run: runs/planar_reach_ppo-seed0}
  analytic-ik: {controller: analytic}
  analytic-ik-calibrated: {controller: analytic, calibrate: {poses: 20}}
  numeric-ik: {controller: numeric}
