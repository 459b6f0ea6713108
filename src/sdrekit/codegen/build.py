"""Compile a generated library with gcc and run it from Python through ctypes, behind the same
interfaces as the Python reference (software-in-the-loop)."""

from __future__ import annotations

import ctypes
import hashlib
import subprocess
from pathlib import Path

import numpy as np

from .._jit.status import Status, path_name
from .._validation import as_vector
from ..controllers.base import Controller, StepInfo
from ..model.discretize import discretize
from .generate import GeneratedC

__all__ = ["GCC_FLAGS", "build", "load", "CController", "CObserver", "struct_type"]

GCC_FLAGS = ("-O2", "-Wall", "-Wextra", "-std=c99", "-pedantic", "-Werror")
"""The flags the verification harness compiles with: any warning is an error."""


def build(gen: GeneratedC, *, cc: str = "gcc", flags=GCC_FLAGS, out: Path | None = None,
          extra_sources=(), name: str | None = None) -> Path:
    """Compile ``gen`` (plus ``extra_sources``) into a shared object and return its path.

    Raises
    ------
    RuntimeError
        With the compiler's output, when it fails (with ``-Werror``: on any warning).
    """
    out_dir = Path(out) if out is not None else gen.out_dir
    out_dir.mkdir(parents=True, exist_ok=True)
    # the name carries a digest of the sources: the dynamic loader caches libraries by path
    digest = hashlib.sha1(gen.c_path.read_bytes() + gen.h_path.read_bytes())
    for src in extra_sources:
        digest.update(Path(src).read_bytes())
    so = out_dir / f"lib{name or gen.prefix}-{digest.hexdigest()[:10]}.so"
    cmd = [cc, *flags, "-fPIC", "-shared", f"-I{gen.out_dir}", "-o", str(so), str(gen.c_path),
           *map(str, extra_sources), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0 or proc.stderr.strip():
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stderr}")
    return so


def _real(gen: GeneratedC):
    return ctypes.c_double if gen.real == "double" else ctypes.c_float


def struct_type(gen: GeneratedC) -> type:
    """A ``ctypes.Structure`` with the layout of ``<prefix>_t``."""
    ct = {"real": _real(gen), "int": ctypes.c_int, "ulong": ctypes.c_ulong}
    members = [(f.name, ct[f.ctype] * f.count if f.ctype == "real" else ct[f.ctype])
               for f in gen.fields]
    return type(f"{gen.prefix}_t", (ctypes.Structure,), {"_fields_": members})


def load(gen: GeneratedC, library: Path | None = None):
    """``(cdll, Struct)``: the compiled library (built when ``library`` is None) with its
    argument types declared, and the ctypes mirror of ``<prefix>_t``."""
    lib = ctypes.CDLL(str(library if library is not None else build(gen)))
    Struct = struct_type(gen)
    ptr = ctypes.POINTER(Struct)
    real_p = ctypes.POINTER(_real(gen))
    p = gen.prefix
    for fn in ("init", "reset"):
        getattr(lib, f"{p}_{fn}").argtypes = [ptr]
        getattr(lib, f"{p}_{fn}").restype = None
    lib[f"{p}_step"].argtypes = [ptr, real_p, real_p]
    lib[f"{p}_step"].restype = ctypes.c_int
    sdc = lib[f"{p}_sdc"]
    sdc.argtypes = [real_p, real_p] + ([real_p] if gen.design.m else [])
    sdc.restype = None
    if gen.is_observer:
        lib[f"{p}_sdc_C"].argtypes = [real_p, real_p]
        lib[f"{p}_sdc_C"].restype = None
    return lib, Struct


class _CBase:
    def __init__(self, gen: GeneratedC, library: Path | None):
        self.generated = gen
        self._lib, self._Struct = load(gen, library)
        self._real = _real(gen)
        self._np_real = np.float64 if gen.real == "double" else np.float32
        self.state = self._Struct()
        self._fn("init")(ctypes.byref(self.state))

    def _fn(self, name):
        return self._lib[f"{self.generated.prefix}_{name}"]

    def _array(self, values) -> ctypes.Array:
        values = np.ascontiguousarray(values, dtype=self._np_real)
        return (self._real * values.size)(*values.tolist())

    def _field(self, name, shape) -> np.ndarray:
        return np.array(getattr(self.state, name)[:], dtype=float).reshape(shape)

    def flags(self, status: int) -> list[str]:
        """Names of the flags set in ``status``."""
        return [name for name, bit in self.generated.flags.items() if status & bit]

    def sdc(self, x):
        """``A(x)``, ``B(x)`` (and ``C(x)`` for an observer) evaluated by the generated C."""
        d = self.generated.design
        A = (self._real * (d.n * d.n))()
        B = (self._real * max(d.n * d.m, 1))()
        xs = self._array(x)
        self._fn("sdc")(xs, A, *([B] if d.m else []))
        out = [np.array(A[:], dtype=float).reshape(d.n, d.n),
               np.array(B[:d.n * d.m], dtype=float).reshape(d.n, d.m)]
        if self.generated.is_observer:
            C = (self._real * (d.p * d.n))()
            self._fn("sdc_C")(xs, C)
            out.append(np.array(C[:], dtype=float).reshape(d.p, d.n))
        return tuple(out)


_STEPS: dict = {}
"""Libraries loaded for batched steps in this process, by source digest (kept alive here)."""


def load_step(c_source: str, h_source: str, prefix: str, name: str) -> int:
    """The address of ``<prefix>_step`` compiled from these sources (with :data:`GCC_FLAGS`) in
    this process: what a sweep's batched kernel calls on each trajectory's copy of the state,
    here or on a Dask worker (see :meth:`CController.batch_step`). The library is kept in the
    model cache by source digest, so a process builds it only when no other has."""
    import os
    import shutil
    import tempfile
    from types import SimpleNamespace

    from ..model.compiled import C_STEPS, cache_dir

    digest = hashlib.sha1((c_source + h_source).encode()).hexdigest()[:16]
    lib = _STEPS.get(digest)
    if lib is None:
        final = cache_dir() / C_STEPS / f"lib{prefix}-{digest}.so"
        if not final.exists():
            final.parent.mkdir(parents=True, exist_ok=True)
            work = Path(tempfile.mkdtemp(dir=final.parent))
            try:
                (work / f"{name}.c").write_text(c_source)
                (work / f"{name}.h").write_text(h_source)
                so = build(SimpleNamespace(out_dir=work, c_path=work / f"{name}.c",
                                           h_path=work / f"{name}.h", prefix=prefix))
                os.replace(so, final)   # atomic: a concurrent builder loads a whole library
            finally:
                shutil.rmtree(work, ignore_errors=True)
        lib = _STEPS[digest] = ctypes.CDLL(str(final))
    return ctypes.cast(lib[f"{prefix}_step"], ctypes.c_void_p).value


class CController(_CBase, Controller):
    """A generated controller behind the :class:`~sdrekit.Controller` protocol: ``ctrl(x)``
    calls ``<prefix>_step``; saturation happens in C.

    Parameters
    ----------
    gen : GeneratedC
        A controller (SDRE or MET-SDRE) from :func:`~sdrekit.codegen.generate_c`.
    library : path, optional
        An already compiled shared object; built with :data:`GCC_FLAGS` otherwise.
    """

    def __init__(self, gen: GeneratedC, library: Path | None = None):
        if gen.is_observer:
            raise TypeError("CController needs a generated controller; use CObserver for a "
                            "Kalman filter")
        Controller.__init__(self, gen.design.n, gen.design.m, saturation=None)
        _CBase.__init__(self, gen, library)
        self.status = 0

    @property
    def K(self) -> np.ndarray:
        """The last good gain held by the C state (``s->K``)."""
        return self._field("K", (self.m, self.n))

    @property
    def P(self) -> np.ndarray:
        """The warm-start Riccati solution (``s->P``)."""
        return self._field("P", (self.n, self.n))

    @property
    def iterations(self) -> int:
        return int(self.state.iterations)

    @property
    def solve_status(self) -> Status:
        """The :class:`~sdrekit._jit.status.Status` of the last Riccati solve (``s->solve``;
        Newton-Kleinman and Hewer designs)."""
        return Status(int(self.state.solve))

    @property
    def path(self) -> str:
        """The solver path of the last solve, in the names of the compiled Python step."""
        return path_name(self.solve_status, discrete=self.generated.design.discrete)

    def reset(self) -> None:
        Controller.reset(self)
        self._fn("reset")(ctypes.byref(self.state))

    def _control(self, x):
        u = (self._real * self.m)()
        self.status = int(self._fn("step")(ctypes.byref(self.state), self._array(x), u))
        names = self.flags(self.status)
        d = self.generated.design
        zone = "LINEAR_ZONE" in names
        if "FAILED" in names:
            status = "held" if d.on_failure == "hold" else "zero"
        else:
            status = "ok"
        K = np.asarray(d.K_zone) if zone else (
            np.zeros((self.m, self.n)) if status == "zero" else self.K)
        info = StepInfo(status, K, "lqr-zone" if zone else d.method, " ".join(names),
                        "SATURATED" in names)
        return np.array(u[:], dtype=float), info

    def batch_step(self) -> dict:
        """What :func:`~sdrekit.sweep` needs to run this controller in its batched kernel (plain
        data: the sources, rebuilt where the chunk runs by :func:`load_step`, the arithmetic,
        the bytes of a reset state, each trajectory's start, and the design's constant
        weights)."""
        gen = self.generated
        state = self._Struct()
        self._fn("init")(ctypes.byref(state))
        d = gen.design
        weights = (d.Q.copy(), d.R.copy()) if d.Q is not None else None   # None: the Gramian
        return {"load": load_step, "real": gen.real, "weights": weights,
                "c_source": gen.c_path.read_text(), "h_source": gen.h_path.read_text(),
                "prefix": gen.prefix, "name": gen.c_path.stem, "state": bytes(state)}

    def gain(self, x):
        """``(K, P, E)`` of one step at ``x`` from a copy of the current C state (the state
        itself is not advanced)."""
        x = as_vector("x", x, self.n)
        saved = self._Struct()
        ctypes.memmove(ctypes.byref(saved), ctypes.byref(self.state), ctypes.sizeof(saved))
        try:
            self._control(x)
            K = self.last_gain()
            P = self.P
        finally:
            ctypes.memmove(ctypes.byref(self.state), ctypes.byref(saved), ctypes.sizeof(saved))
        d = self.generated.design
        A, B = d.sdc.A(x, None), d.sdc.B(x, None)
        if d.dt is not None:
            A, B = discretize(A, B, d.dt, "euler")
        return K, P, np.linalg.eigvals(A - B @ K)

    def last_gain(self) -> np.ndarray:
        """The gain the last step applied (zone gain, held gain or zero included)."""
        d = self.generated.design
        names = self.flags(self.status)
        if "LINEAR_ZONE" in names:
            return np.asarray(d.K_zone, dtype=float)
        if "FAILED" in names and d.on_failure == "zero":
            return np.zeros((self.m, self.n))
        return self.K


class CObserver(_CBase):
    """A generated SDC Kalman filter with the interface of
    :class:`~sdrekit.estimation.SDCKalmanFilter`: ``step(y, u=None) -> x``, ``reset()``, ``x``,
    ``P``, ``L``."""

    def __init__(self, gen: GeneratedC, library: Path | None = None):
        if not gen.is_observer:
            raise TypeError("CObserver needs a generated SDC Kalman filter; use CController for "
                            "a controller")
        super().__init__(gen, library)
        self.status = 0

    @property
    def x(self) -> np.ndarray:
        return self._field("x", (self.generated.design.n,))

    @property
    def P(self) -> np.ndarray:
        n = self.generated.design.n
        return self._field("P", (n, n))

    @property
    def L(self) -> np.ndarray:
        d = self.generated.design
        return self._field("L", (d.n, d.p))

    def reset(self) -> None:
        self._fn("reset")(ctypes.byref(self.state))

    def step(self, y, u=None) -> np.ndarray:
        """One predict + update; returns the new estimate."""
        d = self.generated.design
        y = as_vector("y", y, d.p)
        u_arg = None if u is None or d.m == 0 else self._array(as_vector("u", u, d.m))
        self.status = int(self._fn("step")(ctypes.byref(self.state), self._array(y), u_arg))
        return self.x
