# PPO on dhkin/PlanarReach-v0: two initial learning rates x three seeds (6 trials), each the
# shipped configs/train/planar_reach_ppo.yaml at a quarter of its budget (500k env steps).
# dhkin sweep configs/sweeps/planar_reach_ppo_lr.yaml  ->  runs/sweeps/planar_reach_ppo_lr/
train_config: ../train/planar_reach_ppo.yaml
set:
  n_timesteps: 500000
  checkpoint_freq: 100000
  evaluation.frequency: 100000
seeds: [0, 1, 2]
grid:
  learning_rate.initial: [1.0e-3, 3.0e-4]
num_cpus: 6
cpus_per_trial: 1
max_failures: 2
measure: {episodes: 500, tolerance: 0.05}
