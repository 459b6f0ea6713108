"""The numba backend of an SDC: generated, compiled and cached on disk.

``sdc.compiled("numba")`` returns a :class:`CompiledSDC`, which evaluates the same ``A(x)``,
``B(x)``, ``C(x)`` and plant right-hand side as the SDC (removable singularities exact), and
carries the addresses of its compiled functions so that the SDRE controller, the SDC Kalman
filter and the fixed-step simulator run each step as one compiled call.

The generated source is written once to ``<cache>/numba/sdc_<key>.py``, where ``<key>`` hashes
the expressions, and numba caches its machine code beside it. ``<cache>`` is
``$SDREKIT_CACHE_DIR``, else ``$XDG_CACHE_HOME/sdrekit``, else ``~/.cache/sdrekit``.
"""

from __future__ import annotations

import importlib.util
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from .._validation import as_vector
from ..exceptions import ModelError
from .compile import parameter_values

__all__ = ["CompiledSDC", "cache_dir"]


def cache_dir() -> Path:
    """Where generated model sources and their compiled code are kept."""
    root = os.environ.get("SDREKIT_CACHE_DIR")
    if root:
        return Path(root)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "sdrekit"


def _load_module(sdc):
    from .numba_codegen import generate_source, source_key

    key = source_key(sdc)
    name = f"_sdrekit_sdc_{key}"
    if name in sys.modules:
        return sys.modules[name]
    folder = cache_dir() / "numba"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"sdc_{key}.py"
    if not path.exists():
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
        with os.fdopen(fd, "w") as fh:
            fh.write(generate_source(sdc, key))
        os.replace(tmp, path)  # atomic: concurrent processes see a whole file or none
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except Exception:
        del sys.modules[name]
        raise
    return module


class CompiledSDC:
    """An :class:`~sdrekit.SDC` evaluated by generated, compiled code (numba).

    Use it wherever the SDC is used: it has the same ``A(x)``, ``B(x)``, ``C(x)``, batch and
    ``rhs`` methods and sizes, and any other attribute (``A_expr``, ``verification``, ...) is the
    SDC's. Controllers and filters detect it and run their compiled fast path.

    Parameters
    ----------
    sdc : SDC

    Attributes
    ----------
    sdc : SDC
        The symbolic model it was generated from.
    addresses : dict of str to int
        Addresses of the compiled C-callable functions ``"A"``, ``"B"``, ``"rhs"`` (and
        ``"C"``), for compiled kernels.
    """

    backend = "numba"

    def __init__(self, sdc):
        module = _load_module(sdc)
        self.sdc = sdc
        self.system = sdc.system
        self.name = sdc.name
        self.n, self.m, self.p = sdc.n, sdc.m, sdc.p
        self.addresses = {f: getattr(module, f).address
                          for f in ("A", "B", "C", "rhs") if hasattr(module, f)}
        self.module = module
        given = None not in self.system.parameters.values()
        self._p_default = self._resolve(None) if given else None
        from .._jit.evaluate import evaluate, evaluate_batch

        self._eval, self._eval_batch = evaluate, evaluate_batch

    def __getattr__(self, name):
        if name.startswith("_") or name == "sdc":
            raise AttributeError(name)
        return getattr(self.sdc, name)

    def _resolve(self, params) -> np.ndarray:
        return np.array(parameter_values(self.name, self.system.parameters, params), dtype=float)

    def param_vector(self, params=None) -> np.ndarray:
        """The parameter values in the order the compiled functions take them."""
        if not params and self._p_default is not None:
            return self._p_default
        return self._resolve(params)

    def _matrix(self, which, shape, x, params, u=None):
        if which not in self.addresses:
            raise ModelError(f"{self.name} has no C(x); pass C=... to SDC")
        x = np.ascontiguousarray(as_vector("x", x, self.n))
        out = np.empty(shape)
        u = x if u is None else u
        self._eval(self.addresses[which], x, u, self.param_vector(params), out)
        return out

    def _batch(self, which, shape, X, params):
        if which not in self.addresses:
            raise ModelError(f"{self.name} has no C(x); pass C=... to SDC")
        X = np.ascontiguousarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != self.n:
            raise ValueError(f"X must have shape (N, {self.n}), got {X.shape}")
        out = np.empty((X.shape[0], *shape))
        self._eval_batch(self.addresses[which], X, X[:1], self.param_vector(params), out)
        return out

    def A(self, x, params=None) -> np.ndarray:
        """``A(x)`` as a float64 (n, n) array."""
        return self._matrix("A", (self.n, self.n), x, params)

    def B(self, x, params=None) -> np.ndarray:
        """``B(x)`` as a float64 (n, m) array."""
        return self._matrix("B", (self.n, self.m), x, params)

    def C(self, x, params=None) -> np.ndarray:
        """``C(x)`` as a float64 (p, n) array."""
        return self._matrix("C", (self.p, self.n), x, params)

    def A_batch(self, X, params=None) -> np.ndarray:
        """``A`` at each row of ``X`` (N, n); returns (N, n, n)."""
        return self._batch("A", (self.n, self.n), X, params)

    def B_batch(self, X, params=None) -> np.ndarray:
        """``B`` at each row of ``X`` (N, n); returns (N, n, m)."""
        return self._batch("B", (self.n, self.m), X, params)

    def C_batch(self, X, params=None) -> np.ndarray:
        """``C`` at each row of ``X`` (N, n); returns (N, p, n)."""
        return self._batch("C", (self.p, self.n), X, params)

    def rhs(self, x, u, *, params=None) -> np.ndarray:
        """The plant's ``f(x) + g(x) u`` (compiled from the System's expressions)."""
        u = np.ascontiguousarray(np.atleast_1d(np.asarray(u, dtype=float)))
        if u.shape != (self.m,):
            raise ValueError(f"u must have shape ({self.m},), got {u.shape}")
        return self._matrix("rhs", (self.n,), x, params, u)

    def compiled(self, backend: str = "numba"):
        """Itself (already compiled); ``"numpy"`` gives back the SDC."""
        return self.sdc.compiled(backend)

    def __repr__(self) -> str:
        return f"CompiledSDC({self.sdc!r}, backend='numba')"
