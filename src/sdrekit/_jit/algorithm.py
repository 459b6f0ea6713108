"""The warm-started Riccati solve, written once. The numba kernels (:mod:`.care`, :mod:`.dare`)
and the generated C (``codegen/templates/solve_newton_kleinman.c``, ``solve_hewer.c``) implement
exactly these rules, with the constants below (the C gets them as macros, per real type).

Equation and step
    CARE ``Res(X) = A'X + XA - X G X + Q``, ``G = B R^-1 B'``; Newton-Kleinman in correction
    form ``Ac' N + N Ac = -Res(X)``, ``Ac = A - G X``, ``X <- X + N``. DARE (Hewer)
    ``Res(X) = A'XA - X - A'XB (R + B'XB)^-1 B'XA + Q``, ``Ac' N Ac - N = -Res(X)``,
    ``Ac = A - B K(X)``. The Lyapunov / Stein solve is the symmetric-Kronecker LU up to
    ``KRONECKER_MAX_N`` states, above it the ``O(n^3)`` sign-function / Smith
    iterations of :mod:`.lyapunov` to ``LYAPUNOV_TOL`` (the Newton residual test decides). The
    generated C does the same for Newton-Kleinman and Hewer (the fixed-point design keeps the
    Kronecker certificate).

Stopping rule
    The relative residual ``||Res(X)||_F / (||Q|| + 2 ||A'X|| + ||XGX||)`` (DARE:
    ``||Q|| + ||A'XA|| + ||X|| + ||quad||``) is evaluated at every iterate, the start included.
    Stop with success when it is ``<= rtol``, or when it is ``<= ACCEPT`` and the last relative
    correction ``||N|| / ||X||`` was ``<= STEP`` (quadratic convergence has reached rounding:
    the iterate is exact to working precision). Fail (``NO_CONVERGENCE``) after ``maxiter``
    corrections or on a non-finite residual.

Forward-error test (DARE)
    The DARE residual's scale contains ``||A'XA||``, up to ``|lambda(A)|^2`` times ``||X||``
    (Erdem's A3 at ``dt = 0.01``, ``|x1| ~ 36``: ``|lambda| ~ 6e5``), so a relative residual of
    ``1e-14`` can leave ``X`` and ``K`` wrong in the fourth digit. Each correction measures the
    condition ``cond = step / max(res, EPS)`` (relative correction per relative residual, the
    Stein inverse applied to the actual residual); Hewer stops with success only after at least
    one correction and when, besides the rule above, ``cond max(res, EPS) <= FORWARD`` (the
    estimated relative forward error). When ``cond EPS > FORWARD`` the residual's rounding alone
    exceeds the tolerance: ``NO_CONVERGENCE`` at once (numba: the Schur fallback).

Early stabilization test
    Before a second correction, if ``Q + X0 G X0 > 0`` (DARE ``Q + K0'R K0 > 0``) but the
    first iterate ``X1`` is not positive definite, the start's closed loop is not stable:
    ``NOT_STABILIZING``, try the next start. (A first correction that meets the stopping rule
    is judged by the certificate alone, which is rigorous: two Cholesky factorizations fewer
    on the warm path.)

Certificate (valid for ``Q >= 0``)
    The accepted ``X`` and its closed loop ``Ac`` (CARE ``A - G X``, DARE ``A - B K(X)``) are
    certified stable when Cholesky proves ``X > 0`` and ``S > 0`` with ``S = -(Ac'X + X Ac)``
    (DARE ``X - Ac'X Ac``): Lyapunov's theorem. Otherwise (``Q`` semidefinite makes ``S``
    singular) the solution ``Y`` of ``Ac'Y + Y Ac = -I`` (DARE ``Ac'Y Ac - Y = -I``) must be
    ``> 0``. No certificate: ``NO_CERTIFICATE``. Cholesky accepts a pivot only above
    ``CHOLESKY_MARGIN n max(diag)``.

Starts, in order (each an attempt with its own ``maxiter`` budget)
    1. the extrapolation of the last solutions: ``3 X - 3 Xp + Xpp`` when the warm level is 3
       (error third order in the change of the problem: along a trajectory sampled at 1 kHz
       one Newton step then reaches rounding level), ``2 X - Xp`` when it is 2;
    2. the last solution ``X``, when the warm level is >= 1;
    3. a direct solve polished by the same Newton steps: the matrix sign function of the
       Hamiltonian (CARE; Newton iteration with Frobenius-norm scaling ``sqrt(||Z^-1|| / ||Z||)``
       until the change is below ``SIGN_UNSCALE``, stop at ``SIGN_TOL``, at most
       ``SIGN_MAXITER``) or structure-preserving doubling (DARE;
       ``SDA_TOL``, ``SDA_MAXITER``). For the CARE with two states and one input, the closed
       form of :mod:`.care2` comes first of all (path ``closed-form``; it declines below
       ``CLOSED_FORM_TOL``). A pivot at or below ``LU_TINY`` times the largest entry makes a
       matrix inverse (sign, doubling, closed form) fail.
    Before start 1 the numba CARE kernel (not the generated C, to keep its RAM to the
    solutions) tries a chord start: the extrapolation finished by at most two corrections
    with the Kronecker factorization of the last Newton step, kept in the workspace when that
    step converged after one correction; accepted only when the residual is below ``rtol`` and
    with the certificate; a failed or two-step chord has the next Newton step factor afresh,
    and failures back off (no chord for 1, 3, 7, ... 63 samples). At 1 kHz it finishes most
    samples without building the Kronecker system; where Newton needs more corrections (a
    coarse sample) it is not tried.
    The generated C always holds a start in ``P``: after a reset it is ``P_INIT`` (the LQR
    design at the cold-start state) at warm level 0, tried as start 2 but never extrapolated
    from, so a sequence begins with the first solution.
    Status: ``WARM`` for 1-2, ``DIRECT`` for 3, ``CLOSED_FORM``. The warm level becomes
    ``min(level + 1, 3)`` after ``WARM``, 1 after any other success, and is kept on failure
    (the solution is then unchanged).

Budget
    At most ``2 maxiter`` corrections from warm starts plus ``maxiter`` after the direct solve
    per step. When every start fails, numba returns the negative status and the Python caller
    solves by Schur; the C, which has no Schur method, accepts the last iterate of the last
    attempt if it passes the certificate (flag ``NOT_CONVERGED``), else keeps the last good
    solution (flag ``FAILED``, the controller's fallback policy).
"""

from __future__ import annotations

__all__ = ["CONSTANTS", "constants"]

_DOUBLE = {
    "ACCEPT": 1e-12,
    "STEP": 1e-8,
    "CHOLESKY_MARGIN": 1e-13,
    "SIGN_TOL": 1e-10,
    "SIGN_UNSCALE": 1e-2,
    "SIGN_MAXITER": 100,
    "SDA_TOL": 1e-12,
    "SDA_MAXITER": 60,
    "CLOSED_FORM_TOL": 1e-12,
    "LU_TINY": 1e-14,
    "RTOL": 1e-13,
    "KRONECKER_MAX_N": 6,
    "LYAPUNOV_TOL": 1e-12,
    "LYAPUNOV_MAXITER": 60,
    "EPS": 2.220446049250313e-16,
    "FORWARD": 1e-10,
}
# float: the same margins above rounding, scaled by the unit roundoff ratio (2^-24 / 2^-53 ~ 5e8;
# STEP ~ sqrt(eps))
_FLOAT = {
    "ACCEPT": 5e-4,
    "STEP": 2e-4,
    "CHOLESKY_MARGIN": 5e-5,
    "SIGN_TOL": 1e-4,
    "SIGN_UNSCALE": 1e-2,
    "SIGN_MAXITER": 100,
    "SDA_TOL": 1e-5,
    "SDA_MAXITER": 60,
    "CLOSED_FORM_TOL": 5e-4,
    "LU_TINY": 5e-6,
    "RTOL": 1e-7,
    "KRONECKER_MAX_N": 6,
    "LYAPUNOV_TOL": 1e-5,
    "LYAPUNOV_MAXITER": 60,
    "EPS": 1.1920929e-07,
    "FORWARD": 5e-2,
}
CONSTANTS = {"double": _DOUBLE, "float": _FLOAT}
"""The constants of the note, per arithmetic (``RTOL`` is the default ``rtol``)."""


def constants(real: str = "double") -> dict:
    """A copy of :data:`CONSTANTS` for ``real`` (``"double"`` or ``"float"``)."""
    return dict(CONSTANTS[real])
