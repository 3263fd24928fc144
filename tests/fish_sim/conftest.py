"""Fixtures of the fish_sim tests."""

import pytest
import torch


@pytest.fixture(autouse=True)
def one_torch_thread():
    """The viscous solver's tests run torch on one thread, as the benches do (and CI has two cores)."""
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)
