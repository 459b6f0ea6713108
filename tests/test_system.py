import numpy as np
import pytest
import sympy as sp

import sdrekit as sk

x1, x2, u, a = sp.symbols("x1 x2 u a")


def erdem_system(**kw):
    return sk.System([x1, x2], [u], [-x1 + x1 * x2**2, -x2], [[0], [x1]], **kw)


def test_sizes_and_numeric_rhs():
    s = erdem_system(name="erdem")
    assert (s.n, s.m, s.p) == (2, 1, 0)
    # thesis (3.6) at x = (2, 3), u = 0.5
    np.testing.assert_allclose(s.rhs([2.0, 3.0], [0.5]), [-2 + 2 * 9, -3 + 2 * 0.5])


def test_states_by_name_and_flat_g():
    s = sk.System(["p", "v"], ["F"], ["v", "-p"], ["0", "1"])
    np.testing.assert_allclose(s.rhs([1.0, 2.0], 3.0), [2.0, 2.0])


@pytest.mark.parametrize("kwargs, match", [
    (dict(f=[-x1, -x2, 0]), r"f must be \(2, 1\), got shape \(3, 1\)"),
    (dict(g=[[0, 1], [x1, 0]]), r"g must be \(2, 1\), got \(2, 2\)"),
    (dict(f=[-x1 * u, -x2]), "depends on the inputs.*control-affine"),
    (dict(g=[[0], [u]]), "depends on the inputs"),
    (dict(f=[-a * x1, -x2]), r"uses \['a'\], which are neither states"),
])
def test_clear_errors(kwargs, match):
    base = dict(states=[x1, x2], inputs=[u], f=[-x1, -x2], g=[[0], [x1]])
    with pytest.raises(sk.ModelError, match=match):
        sk.System(**{**base, **kwargs})


def test_duplicate_state_rejected():
    with pytest.raises(sk.ModelError, match="duplicate"):
        sk.System([x1, x1], [u], [0, 0], [[0], [1]])


def test_parameters_default_symbolic_and_substituted():
    s = sk.System([x1], [u], [-a * x1], [[1]], parameters={a: 2.0})
    np.testing.assert_allclose(s.rhs([1.0], [0.0]), [-2.0])
    np.testing.assert_allclose(s.rhs([1.0], [0.0], params={"a": 5.0}), [-5.0])
    sym = sk.System([x1], [u], [-a * x1], [[1]], parameters={a: None})
    with pytest.raises(sk.ModelError, match=r"parameters \['a'\] have no value"):
        sym.rhs([1.0], [0.0])
    fixed = sym.with_parameters(a=3.0)
    assert not fixed.parameters
    np.testing.assert_allclose(fixed.rhs([1.0], [0.0]), [-3.0])
    with pytest.raises(sk.ModelError, match="no parameter 'b'"):
        sym.with_parameters(b=1.0)


def test_outputs():
    s = erdem_system(h=[x1 + x2], outputs=["y"])
    np.testing.assert_allclose(s.output([1.0, 2.0]), [3.0])
    with pytest.raises(sk.ModelError, match="no output map"):
        erdem_system().output([1.0, 2.0])


def test_linearize_at_origin_and_off_equilibrium():
    A, B = erdem_system().linearize()
    np.testing.assert_allclose(A, -np.eye(2))
    np.testing.assert_allclose(B, [[0.0], [0.0]])
    with pytest.raises(sk.ModelError, match="not an equilibrium"):
        erdem_system().linearize([1.0, 1.0])


def test_autonomous_system_without_inputs():
    s = sk.System([x1, x2], [], [x2, -x1], [])
    assert s.m == 0 and s.g.shape == (2, 0)
    np.testing.assert_allclose(s.rhs([1.0, 2.0], []), [2.0, -1.0])
