"""dhkin_train: training from YAML configs, evaluation against IK controllers, the ``dhkin`` CLI."""

__all__: list[str] = []
