# PPO on dhkin/PumaReach-v0 (position goals, dense reward): 256 copies of the torch vector env
# (vectorization: torch, through dhkin_envs.sb3.SB3VecEnv), VecNormalize.
# gamma 0.95 (0.9 learned faster at first but stalled lower); the learning rate decays to 0 for
# the final precision. Measured result (short of the 95% target): configs/train/RESULTS.md.
algo: ppo
env_id: dhkin/PumaReach-v0
n_envs: 256
vectorization: torch
normalize: true
n_timesteps: 4000000
seed: 0
threads: 1
checkpoint_freq: 250000
evaluation: {episodes: 100, frequency: 250000, tolerance: 0.05}
policy: MlpPolicy
n_steps: 64
batch_size: 1024
n_epochs: 10
gamma: 0.95
gae_lambda: 0.95
learning_rate: {schedule: linear, initial: 1.0e-3, final: 0.0}
policy_kwargs: {net_arch: [128, 128], log_std_init: -0.5}
