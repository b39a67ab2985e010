# PPO on dhkin/PlanarReach-v0 with every episode's arm perturbed (robot_randomization: the link
# lengths a drawn as nominal + N(0, (2 cm)^2) per episode): otherwise planar_reach_ppo.yaml. A
# policy for an arm whose table is not trusted: configs/compare/planar_reach_model_error_randomized.yaml
# compares it on a miscalibrated arm with IK on the nominal table. Measured result:
# configs/train/RESULTS.md.
algo: ppo
env_id: dhkin/PlanarReach-v0
env_kwargs: {robot_randomization: {a: 0.02}}
n_envs: 256
vectorization: torch
normalize: true
n_timesteps: 3000000
seed: 0
threads: 1
checkpoint_freq: 250000
evaluation: {episodes: 100, frequency: 250000, tolerance: 0.05}
policy: MlpPolicy
n_steps: 64
batch_size: 1024
n_epochs: 10
gamma: 0.99
gae_lambda: 0.95
learning_rate: {schedule: linear, initial: 1.0e-3, final: 0.0}
policy_kwargs: {net_arch: [128, 128], log_std_init: -0.5}
