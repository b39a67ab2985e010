# APG (analytic policy gradients) on dhkin/PumaReach-v0 (position goals): 256 copies of the
# differentiable torch vector env, windows of 10 steps backpropagated through the PUMA's FK,
# the joint clip's gradient passed straight through, observations normalised, no critic, the
# learning rate decaying to 0. Measured result: configs/train/RESULTS.md (## APG).
algo: apg
env_id: dhkin/PumaReach-v0
n_envs: 256
normalize: true
n_timesteps: 6000000
seed: 0
threads: 1
checkpoint_freq: 1000000
evaluation: {episodes: 100, frequency: 1000000, tolerance: 0.01}
window: 10
gamma: 0.99
learning_rate: {schedule: linear, initial: 3.0e-3, final: 0.0}
clip_gradient: straight_through
critic: false
policy_kwargs: {net_arch: [128, 128]}
