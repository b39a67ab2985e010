# APG (analytic policy gradients) on dhkin/PlanarReach-v0: 256 copies of the differentiable
# torch vector env, windows of 10 steps backpropagated through the kinematics, the joint clip's
# gradient passed straight through, observations normalised (running mean/std in the model),
# the learning rate decaying to 0. A learned critic (SHAC) closes each window with gamma^10 V(s)
# after the first 1M steps (it trains from the start): it carries the value of going the long
# way round a joint limit back into the window. Measured result: configs/train/RESULTS.md (## APG).
algo: apg
env_id: dhkin/PlanarReach-v0
n_envs: 256
normalize: true
n_timesteps: 10000000
seed: 0
threads: 1
checkpoint_freq: 200000
evaluation: {episodes: 100, frequency: 1000000, tolerance: 0.01}
window: 10
gamma: 0.99
learning_rate: {schedule: linear, initial: 3.0e-3, final: 0.0}
clip_gradient: straight_through
critic: true
critic_start: 1000000
critic_iterations: 2
policy_kwargs: {net_arch: [64, 64]}
