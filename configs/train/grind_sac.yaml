# SAC on dhkin/Grind-v0, one copy, VecNormalize on observations.
# A modest budget on this shared machine; measured result: configs/train/RESULTS.md.
algo: sac
env_id: dhkin/Grind-v0
n_envs: 1
vectorization: dummy
normalize: {norm_reward: false}
n_timesteps: 10000
seed: 0
threads: 1
checkpoint_freq: 5000
evaluation: {episodes: 20, frequency: 5000}
policy: MlpPolicy
learning_starts: 2000
buffer_size: 100000
batch_size: 256
gamma: 0.98
learning_rate: 3.0e-4
policy_kwargs: {net_arch: [128, 128]}
