import numpy as np
import pytest
from codegen_models import cartpole_sdc, load_cell_sdc

from sdrekit.riccati import dlqr


@pytest.fixture(scope="session")
def cartpole():
    return cartpole_sdc()


@pytest.fixture(scope="session")
def load_cell():
    return load_cell_sdc()


@pytest.fixture(scope="session")
def cartpole_lqr_gain(cartpole):
    """The LQR gain of the Euler-discretized model at the origin (thesis (4.18)-(4.19))."""
    from codegen_models import CARTPOLE_DT, CARTPOLE_Q, CARTPOLE_R

    A, B = cartpole.A(np.zeros(4)), cartpole.B(np.zeros(4))
    K, _, _ = dlqr(np.eye(4) + CARTPOLE_DT * A, CARTPOLE_DT * B, CARTPOLE_Q, CARTPOLE_R)
    return K


@pytest.fixture(scope="session")
def codegen_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("codegen")
