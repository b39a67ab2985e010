# Grind: the PPO policy of configs/train/grind_ppo.yaml against the resolved-rate IK
# controller, on the same 500 seeded profiles. Train first:
#   dhkin train configs/train/grind_ppo.yaml             (writes runs/grind_ppo-seed0)
#   dhkin compare configs/compare/grind.yaml
env_id: dhkin/Grind-v0
episodes: 500
seed: 3000000000
methods:
  ppo: {run: runs/grind_ppo-seed0}
  resolved-rate: {controller: resolved-rate}
