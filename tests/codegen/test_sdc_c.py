"""The generated SDC evaluation: C printing, removable singularities at their exact limit, and
C == Python at random states."""

import numpy as np
import pytest
import sympy as sp
from codegen_models import CARTPOLE_Q, CARTPOLE_R
from hypothesis import given, settings
from hypothesis import strategies as st

import sdrekit as sk
from sdrekit import codegen
from sdrekit.codegen.printer import CPrinter
from sdrekit.model.singular import Sinc

EDGE = [0.0, 1e-300, -1e-12, 3e-7, -5e-5, 9.9999e-5, -1e-4, 1.00001e-4, 1e-3, -0.3, 0.7, 1.5]


def test_printer_literals_and_powers():
    x = sp.Symbol("x")
    double, single = CPrinter("double"), CPrinter("float")
    assert double.doprint(sp.Float(0.1) * x) == "0.1*x"
    assert single.doprint(sp.Float(9068.8) * x) == "9068.8F*x"
    assert double.doprint(x**3) == "(x*x*x)"
    assert double.doprint(x**-2) == "(1.0/(x*x))"
    assert single.doprint(sp.sqrt(x)) == "sqrtf(x)"
    assert double.doprint(Sinc(2 * x)) == "sdc_sinc(2*x)"
    with pytest.raises(ValueError, match="real must be 'double' or 'float', got 'half'"):
        CPrinter("half")


@pytest.fixture(scope="module")
def removable(codegen_dir):
    # every removable singularity sdrekit knows, and the half-angle form (1 - cos q)/q^2
    q = sp.symbols("q1:6")
    A = -sp.diag(sp.sin(q[0]) / q[0], sp.sinh(q[1]) / q[1], sp.tan(q[2]) / q[2],
                 (sp.exp(q[3]) - 1) / q[3], sp.log(1 + q[4]) / q[4])
    A[0, 1] = (1 - sp.cos(q[1])) / q[1] ** 2 * q[0]
    system = sk.System(list(q), [sp.Symbol("u")], list(A * sp.Matrix(q)), [[1]] * 5,
                       name="removable")
    sdc = sk.SDC(system, A)
    ctrl = sk.SDRE(sdc, np.eye(5), 1.0)
    return sdc, {real: codegen.CController(codegen.generate_c(ctrl, codegen_dir / f"rem-{real}",
                                                              real=real))
                 for real in ("double", "float")}


@pytest.mark.parametrize("real, tol", [("double", 4e-16), ("float", 2e-7)])
def test_removable_singularities_at_and_near_zero(removable, real, tol):
    sdc, c = removable
    source = c[real].generated.c_path.read_text()
    for helper in ("sdc_sinc", "sdc_sinhc", "sdc_tanc", "sdc_exprel", "sdc_log1pc"):
        assert f"static real {helper}(real a)" in source
    for a in EDGE:
        x = np.full(5, a)
        A_c, _ = c[real].sdc(x)
        A_py = sdc.A(x)
        assert np.all(np.isfinite(A_c))
        np.testing.assert_allclose(A_c, A_py, rtol=tol, atol=tol)
    np.testing.assert_allclose(np.diag(c[real].sdc(np.zeros(5))[0]), -np.ones(5), rtol=0)


@pytest.fixture(scope="module")
def cartpole_c(cartpole, codegen_dir):
    ctrl = sk.SDRE(cartpole, CARTPOLE_Q, CARTPOLE_R)
    return {real: codegen.CController(codegen.generate_c(ctrl, codegen_dir / f"sdc-{real}",
                                                         real=real))
            for real in ("double", "float")}


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-3.0, 3.0), min_size=4, max_size=4),
       st.sampled_from([1.0, 1e-3, 1e-5, 0.0]))
def test_cartpole_sdc_c_equals_python(cartpole, cartpole_c, x, phi_scale):
    # (4.16) carries sin(phi)/phi: exact at phi = 0 and near it
    x = np.array(x)
    x[2] *= phi_scale
    A_py, B_py = cartpole.A(x), cartpole.B(x)
    for real, tol in (("double", 1e-14), ("float", 1e-6)):
        A_c, B_c = cartpole_c[real].sdc(x)
        scale = max(np.abs(A_py).max(), 1.0)
        np.testing.assert_allclose(A_c, A_py, rtol=tol, atol=tol * scale)
        np.testing.assert_allclose(B_c, B_py, rtol=tol, atol=tol * np.abs(B_py).max())
