"""Figures for the analysis results (matplotlib, imported lazily)."""

from __future__ import annotations

import numpy as np

__all__ = ["surface_figure"]


def surface_figure(mesh, surfaces, *, title: str = "", zlabel: str = "", xlabel: str = "x1",
                   ylabel: str = "x2", clip=None):
    """Overlaid 3-D surfaces over a grid from :func:`~sdrekit.analysis.surfaces.plane`.

    Parameters
    ----------
    mesh : (X, Y) arrays of the grid
    surfaces : sequence of (label, Z, color); Z has the grid's shape (NaN where undefined)
    clip : (low, high), optional
        Clip the values for display (the surfaces of figs 3.2-3.10 run to +-infinity); the
        caption should say so.
    """
    from ..plot import _pyplot

    plt = _pyplot()
    X, Y = mesh
    fig = plt.figure(figsize=(7.5, 5.2))
    ax = fig.add_subplot(projection="3d")
    handles = []
    for label, Z, color in surfaces:
        Z = np.asarray(Z, dtype=float)
        if clip is not None:
            Z = np.clip(Z, *clip)
        ax.plot_surface(X, Y, Z, color=color, alpha=0.55, linewidth=0, antialiased=True,
                        rstride=max(1, X.shape[0] // 60), cstride=max(1, X.shape[1] // 60))
        handles.append(plt.Line2D([0], [0], color=color, lw=6, alpha=0.6, label=label))
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_zlabel(zlabel)
    ax.set_title(title)
    ax.legend(handles=handles, loc="upper left")
    fig.tight_layout()
    return fig
