import os

import matplotlib
import numpy as np
import pytest
import sympy as sp
from threadpoolctl import threadpool_limits

import sdrekit as sk
import sdrekit.systems

matplotlib.use("Agg")
# no background kernel build competing with the tests (solver="auto" then uses Schur until a
# compiled Newton solve in the session has built the kernels; answers agree to 1e-12)
os.environ.setdefault("SDREKIT_BACKGROUND_WARMUP", "0")


@pytest.fixture(scope="session", autouse=True)
def single_threaded_blas():
    """Small matrices: threaded BLAS only adds contention (25x slower on a loaded 2-core box)."""
    with threadpool_limits(limits=1):
        yield


@pytest.fixture(scope="session")
def erdem_case():
    return sk.systems.erdem()


@pytest.fixture(scope="session")
def cp():
    """The cart-pole case study and its compiled SDC (4.16)."""
    case = sk.systems.cartpole()
    return case, case.sdc.compiled()


@pytest.fixture()
def xs():
    """Seeded random states in [-3, 3]^2."""
    return np.random.default_rng(1).uniform(-3, 3, (25, 2))


@pytest.fixture(scope="session")
def pendulum():
    """A pendulum with a removable singularity in its SDC form."""
    q, w, u = sp.symbols("q w u")
    system = sk.System([q, w], [u], [w, -9.81 * sp.sin(q)], [[0], [1]], name="pendulum")
    return system, sk.SDC(system, [[0, 1], [-9.81 * sp.sin(q) / q, 0]])


_SLOW_FOLDERS = {"studies", "codegen"}
"""Whole thesis studies and C builds (gcc, emulators) belong to the slow tier (``-m slow``)."""


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.path.parent.name in _SLOW_FOLDERS:
            item.add_marker(pytest.mark.slow)
