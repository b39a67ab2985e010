# planar_reach_model_error.yaml with a second policy: PPO trained with every episode's arm
# perturbed (configs/train/planar_reach_ppo_randomized.yaml) beside PPO trained on the nominal
# arm, on the miscalibrated arm (a1 +2 cm, a2 -1.5 cm), against IK on the nominal table and
# calibrated. Train first:
#   dhkin train configs/train/planar_reach_ppo.yaml              (runs/planar_reach_ppo-seed0)
#   dhkin train configs/train/planar_reach_ppo_randomized.yaml   (runs/planar_reach_ppo_randomized-seed0)
env_id: dhkin/PlanarReach-v0
env_kwargs: {robot: configs/compare/planar2r_miscalibrated.yaml}
model_robot: planar2r
episodes: 500
seed: 3000000000
thresholds: [0.01, 0.001]
gif: false
methods:
  ppo: {run: runs/planar_reach_ppo-seed0}
  ppo-randomized: {run: runs/planar_reach_ppo_randomized-seed0}
  analytic-ik: {controller: analytic}
  analytic-ik-calibrated: {controller: analytic, calibrate: {poses: 20}}
