# PlanarReach: the PPO policy of configs/train/planar_reach_ppo.yaml against the IK
# controllers, on the same 500 seeded episodes. Train first:
#   dhkin train configs/train/planar_reach_ppo.yaml      (writes runs/planar_reach_ppo-seed0)
#   dhkin compare configs/compare/planar_reach.yaml
env_id: dhkin/PlanarReach-v0
episodes: 500
seed: 3000000000
thresholds: [0.01, 0.001]
methods:
  ppo: {run: runs/planar_reach_ppo-seed0}
  analytic-ik: {controller: analytic}
  numeric-ik: {controller: numeric}
