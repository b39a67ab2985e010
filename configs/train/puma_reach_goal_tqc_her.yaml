# TQC (sb3-contrib) with HER on dhkin/PumaReachGoal-v0 (sparse reward), one copy.
# Measured result: configs/train/RESULTS.md.
algo: tqc
env_id: dhkin/PumaReachGoal-v0
env_kwargs: {reward_type: sparse}
n_envs: 1
vectorization: dummy
normalize: {norm_reward: false}
n_timesteps: 8000
seed: 0
threads: 1
checkpoint_freq: 4000
evaluation: {episodes: 50, frequency: 4000, tolerance: 0.05}
policy: MultiInputPolicy
learning_starts: 1000
buffer_size: 100000
batch_size: 256
gamma: 0.95
tau: 0.05
learning_rate: 1.0e-3
replay_buffer_class: HerReplayBuffer
replay_buffer_kwargs: {n_sampled_goal: 4, goal_selection_strategy: future}
policy_kwargs: {net_arch: [128, 128], n_critics: 2, n_quantiles: 25}
top_quantiles_to_drop_per_net: 2
