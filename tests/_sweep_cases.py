"""The cart-pole sweep set-up shared by the sweep tests (Python and generated-C controllers)."""

import numpy as np

Q_CP = np.diag([1e3, 1.0, 5e3, 1e2])   # Appendix A's Q on (x, v, phi, w), R = 1
DT, T_FINAL = 0.005, 1.5


def starts():
    """Recovering, saturating and falling initial states."""
    return np.array([[0.0, 0.0, 0.05, 0.0], [0.1, 0.0, 0.15, -0.3], [0.0, 0.2, -0.25, 1.0],
                     [0.0, 0.0, 0.6, 2.0]])
