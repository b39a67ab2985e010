# rl-baselines3-zoo hyperparameters for the dhkin envs, keyed by env id (the zoo's layout).
# Run with:
#   python -m rl_zoo3.train --gym-packages dhkin_envs --env dhkin/PlanarReach-v0 --algo ppo \
#       -conf configs/zoo/dhkin.yml
# PPO over 8 DummyVecEnv copies (the zoo makes its own envs, so not the torch vector env of
# configs/train/planar_reach_ppo.yaml); tested for 1,000 steps in tests/test_train_zoo.py.
dhkin/PlanarReach-v0:
  n_envs: 8
  policy: 'MlpPolicy'
  n_timesteps: !!float 6.0e5
  normalize: "{'norm_obs': True, 'norm_reward': True, 'gamma': 0.9}"
  n_steps: 512
  batch_size: 64
  n_epochs: 10
  gamma: 0.9
  gae_lambda: 0.95
  learning_rate: !!float 3.0e-4
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=[64, 64])"
