"""Reference trajectories shared by the analysis tests (generated, deterministic)."""
import numpy as np
import pytest

from harness.analysis import systems

LORENZ_DT = 0.01


@pytest.fixture(scope="session")
def lorenz_states():
    """Lorenz (10, 28, 8/3), 40,000 samples at dt = 0.01 after a transient, (n, 3)."""
    return systems.lorenz(40_000, dt=LORENZ_DT)


@pytest.fixture(scope="session")
def henon_states():
    """Hénon (1.4, 0.3), 20,000 iterates, (n, 2)."""
    return systems.henon(20_000)


@pytest.fixture
def rng():
    return np.random.default_rng(20240611)
