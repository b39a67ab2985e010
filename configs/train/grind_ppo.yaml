# PPO on dhkin/Grind-v0 (the course's grinding scenario), 8 copies, VecNormalize.
# A modest budget on this shared machine; measured result: configs/train/RESULTS.md.
algo: ppo
env_id: dhkin/Grind-v0
n_envs: 8
vectorization: dummy
normalize: true
n_timesteps: 50000
seed: 0
threads: 1
checkpoint_freq: 25000
evaluation: {episodes: 20, frequency: 25000}
policy: MlpPolicy
n_steps: 256
batch_size: 256
n_epochs: 10
gamma: 0.98
gae_lambda: 0.95
learning_rate: 3.0e-4
policy_kwargs: {net_arch: [128, 128], log_std_init: -1.0}
