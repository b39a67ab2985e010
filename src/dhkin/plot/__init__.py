"""Pictures of robots, trajectories and results (matplotlib, imported lazily inside functions)."""
