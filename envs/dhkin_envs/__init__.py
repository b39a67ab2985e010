"""dhkin_envs: Gymnasium environments on dhkin robots (reaching, grinding).

The environments, the torch-batched vector env and the Stable-Baselines3 adapter arrive with
their own issue; this package is the layer's skeleton, importing only dhkin and gymnasium.
"""

__all__: list[str] = []
