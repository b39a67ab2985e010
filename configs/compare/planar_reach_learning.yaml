# Learning through the kinematics against model-free RL and the closed form, on PlanarReach's
# same 500 seeded episodes: PPO (model-free), APG (gradients through the differentiable
# vector env), learned IK (an MLP trained through fk, alone and with 3 ik.solve iterations),
# analytic IK. Train first:
#   dhkin train configs/train/planar_reach_ppo.yaml     (runs/planar_reach_ppo-seed0)
#   dhkin train configs/train/planar_reach_apg.yaml     (runs/planar_reach_apg-seed0)
#   dhkin train-ik --robot planar2r --time-limit 120    (runs/ik-planar2r-seed0)
env_id: dhkin/PlanarReach-v0
episodes: 500
seed: 3000000000
thresholds: [0.01, 0.001]
methods:
  ppo: {run: runs/planar_reach_ppo-seed0}
  apg: {run: runs/planar_reach_apg-seed0}
  learned-ik: {learned_ik: runs/ik-planar2r-seed0}
  learned-ik-refined: {learned_ik: runs/ik-planar2r-seed0, refine: 3}
  analytic-ik: {controller: analytic}
