"""Test-wide settings and fixtures.

Hypothesis runs derandomized, so CI sees the same examples every run.
"""

from collections.abc import Iterator

import pytest
import torch
from hypothesis import settings

settings.register_profile("dhkin", derandomize=True, deadline=None)
settings.load_profile("dhkin")


@pytest.fixture
def one_thread() -> Iterator[None]:
    """Run the test with one torch thread (restored after)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)
