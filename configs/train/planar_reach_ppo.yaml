# PPO on dhkin/PlanarReach-v0 (dense reward), 8 copies, VecNormalize.
# A short horizon (gamma 0.9) suits a dense distance reward: the return is dominated by the next
# second of motion. Measured result: configs/train/RESULTS.md.
algo: ppo
env_id: dhkin/PlanarReach-v0
n_envs: 8
vectorization: dummy
normalize: true
n_timesteps: 600000
seed: 0
threads: 1
checkpoint_freq: 50000
evaluation: {episodes: 100, frequency: 50000, tolerance: 0.05}
policy: MlpPolicy
n_steps: 512
batch_size: 64
n_epochs: 10
gamma: 0.9
gae_lambda: 0.95
learning_rate: 3.0e-4
policy_kwargs: {net_arch: [64, 64], log_std_init: -0.5}
