"""The numba backend of an SDC: generated, compiled and cached on disk.

``sdc.compiled("numba")`` returns a :class:`CompiledSDC`, which evaluates the same ``A(x)``,
``B(x)``, ``C(x)`` and plant right-hand side as the SDC (removable singularities exact), and
carries the addresses of its compiled functions so that the SDRE controller, the SDC Kalman
filter and the fixed-step simulator run each step as one compiled call.

The disk cache
--------------
The generated source is written to ``<cache>/numba/sdc_<key>.py``, where ``<key>`` hashes the
expressions, the code generator, numba's and sdrekit's versions; numba caches its machine code
beside it. The file carries the SHA-256 of its body and is verified on every load: a truncated,
edited or corrupted file is rebuilt, with one warning. Files are written atomically (a
temporary file and ``os.replace``) under a file lock, so concurrent processes see a whole
file or none. ``<cache>`` is ``$SDREKIT_CACHE_DIR``, else the per-user cache directory of
``platformdirs`` (``~/.cache/sdrekit`` on Linux); when it is not writable, a per-user
temporary directory is used instead, with one warning. ``sdrekit cache info`` and
``sdrekit cache clear`` show and empty it.
"""

from __future__ import annotations

import getpass
import hashlib
import importlib.util
import os
import sys
import tempfile
import threading
import warnings
from pathlib import Path

import numpy as np

from .._validation import as_real_array, as_vector
from .._version import __version__
from ..exceptions import ModelError
from .compile import parameter_values

__all__ = ["CompiledSDC", "cache_dir", "cache_info", "clear_cache", "C_STEPS"]

_HEADER = "# sha256 "
C_STEPS = "c-steps"
"""Folder of the cache holding generated C controller libraries built for batched sweeps
(:func:`sdrekit.codegen.build.load_step`)."""
_LOCK = threading.Lock()
_fallback: Path | None = None


def _configured_dir() -> Path:
    root = os.environ.get("SDREKIT_CACHE_DIR")
    if root:
        return Path(root)
    import platformdirs

    return Path(platformdirs.user_cache_dir("sdrekit", appauthor=False))


def _temp_dir() -> Path:
    try:
        user = getpass.getuser()
    except (KeyError, OSError):
        user = str(os.getuid()) if hasattr(os, "getuid") else "user"
    return Path(tempfile.gettempdir()) / f"sdrekit-cache-{user}"


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=folder, suffix=".probe")
        os.close(fd)
        os.unlink(probe)
        return True
    except OSError:
        return False


def cache_dir() -> Path:
    """Where generated model sources and their compiled code are kept (see the module
    docstring): the configured directory, or the per-user temporary fallback when that one is
    not writable."""
    global _fallback
    configured = _configured_dir()
    if _writable(configured / "numba"):
        return configured
    with _LOCK:
        if _fallback is None:
            _fallback = _temp_dir()
            warnings.warn(f"sdrekit cache directory {configured} is not writable; using "
                          f"{_fallback} instead (set SDREKIT_CACHE_DIR to choose)",
                          RuntimeWarning, stacklevel=3)
    return _fallback


def _versions() -> str:
    import numba

    return f"numba {numba.__version__}, sdrekit {__version__}"


def _digest(body: str) -> str:
    return hashlib.sha256(body.encode()).hexdigest()


def _read_verified(path: Path) -> bool:
    """Whether ``path`` holds a whole, unmodified generated source."""
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError):
        return False
    first, _, body = text.partition("\n")
    return first.startswith(_HEADER) and first[len(_HEADER):].strip() == _digest(body)


def _write_atomic(folder: Path, path: Path, body: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(f"{_HEADER}{_digest(body)}\n{body}")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _source_path(sdc) -> tuple[Path, str]:
    from .numba_codegen import source_key

    h = hashlib.sha256(source_key(sdc).encode())
    h.update(_versions().encode())
    key = h.hexdigest()[:24]
    return cache_dir() / "numba" / f"sdc_{key}.py", key


def _ensure_source(generate, path: Path, key: str) -> None:
    """Write the generated source (``generate(key)``) unless a verified copy exists; rebuild a
    damaged one."""
    from filelock import FileLock

    if _read_verified(path):
        return
    with FileLock(str(path) + ".lock", timeout=300):
        if _read_verified(path):
            return  # another process wrote it meanwhile
        if path.exists():
            warnings.warn(f"sdrekit: the cached model source {path} is damaged; rebuilding it",
                          RuntimeWarning, stacklevel=4)
            for stale in (path.parent / "__pycache__").glob(f"{path.stem}.*"):
                stale.unlink(missing_ok=True)
        _write_atomic(path.parent, path, generate(key))


def _exec(name: str, path: Path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except Exception:
        del sys.modules[name]
        raise
    return module


def _load_module(sdc):
    from .numba_codegen import generate_source

    path, key = _source_path(sdc)
    return _load(path, key, lambda k: generate_source(sdc, k))


def _load(path: Path, key: str, generate):
    name = f"_sdrekit_{path.stem}"
    if name in sys.modules:
        return sys.modules[name]
    _ensure_source(generate, path, key)
    try:
        return _exec(name, path)
    except Exception as exc:  # a damaged numba cache beside a good source: rebuild both
        warnings.warn(f"sdrekit: loading the cached model {path} failed ({exc}); rebuilding it",
                      RuntimeWarning, stacklevel=3)
        for stale in (path.parent / "__pycache__").glob(f"{path.stem}.*"):
            stale.unlink(missing_ok=True)
        path.unlink(missing_ok=True)
        _ensure_source(generate, path, key)
        return _exec(name, path)


def _weight_module(system, weights: dict):
    """The compiled weight functions of ``weights`` (name -> SymPy matrix), cached on disk
    beside the models' (``sdw_<key>.py``)."""
    from .numba_codegen import generate_weight_source, weight_key

    h = hashlib.sha256(weight_key(system, weights).encode())
    h.update(_versions().encode())
    key = h.hexdigest()[:24]
    path = cache_dir() / "numba" / f"sdw_{key}.py"
    return _load(path, key, lambda k: generate_weight_source(system, weights, k))


def cache_info() -> dict:
    """The cache's location, file count and size in bytes."""
    folder = cache_dir()
    files = [p for p in folder.rglob("*") if p.is_file()]
    return {"path": str(folder), "files": len(files),
            "bytes": int(sum(p.stat().st_size for p in files)),
            "sources": len(list((folder / "numba").glob("sdc_*.py")))}


def clear_cache() -> int:
    """Delete every generated source and compiled file in the cache (the generated C steps of
    sweeps included); the number removed."""
    folder = cache_dir() / "numba"
    removed = 0
    for p in sorted(folder.rglob("*"), reverse=True):
        if p.is_file() and (p.name.startswith(("sdc_", "sdw_"))
                            or p.suffix in (".nbi", ".nbc", ".lock")):
            p.unlink(missing_ok=True)
            removed += 1
    for p in (cache_dir() / C_STEPS).glob("lib*.so"):
        p.unlink(missing_ok=True)
        removed += 1
    return removed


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
        X = np.ascontiguousarray(as_real_array("X", X))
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
        u = np.ascontiguousarray(as_real_array("u", u).reshape(-1))
        if u.shape != (self.m,):
            raise ValueError(f"u must have shape ({self.m},), got {u.shape}")
        return self._matrix("rhs", (self.n,), x, params, u)

    def weight_addresses(self, weights: dict) -> dict:
        """Addresses of compiled state-dependent weights, same signature as the model's
        functions: ``weights`` maps ``"Q"`` / ``"R"`` to a SymPy matrix in the states (and
        parameters) of this model's System; the functions write its row-major entries."""
        module = _weight_module(self.system, weights)
        return {name: getattr(module, name).address for name in weights}

    def compiled(self, backend: str = "numba"):
        """Itself (already compiled); ``"numpy"`` gives back the SDC."""
        return self.sdc.compiled(backend)

    def __repr__(self) -> str:
        return f"CompiledSDC({self.sdc!r}, backend='numba')"
