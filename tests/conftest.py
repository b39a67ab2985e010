"""Test-wide settings: hypothesis runs derandomized, so CI sees the same examples every run."""

from hypothesis import settings

settings.register_profile("dhkin", derandomize=True, deadline=None)
settings.load_profile("dhkin")
