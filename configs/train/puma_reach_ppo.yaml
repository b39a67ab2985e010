# PPO on dhkin/PumaReach-v0 (position goals, dense reward), 8 copies, VecNormalize.
# The PlanarReach settings with a longer budget. Measured result: configs/train/RESULTS.md.
algo: ppo
env_id: dhkin/PumaReach-v0
n_envs: 8
vectorization: dummy
normalize: true
n_timesteps: 1000000
seed: 0
threads: 1
checkpoint_freq: 100000
evaluation: {episodes: 100, frequency: 100000, tolerance: 0.05}
policy: MlpPolicy
n_steps: 512
batch_size: 64
n_epochs: 10
gamma: 0.9
gae_lambda: 0.95
learning_rate: 3.0e-4
policy_kwargs: {net_arch: [64, 64], log_std_init: -0.5}
