"""What the report's figure modules share: saving, the regime shading and the paper's curves.

Figures are drawn on :class:`matplotlib.figure.Figure` objects, never through
pyplot, so no backend is chosen and nothing global changes.
"""

import json
from pathlib import Path

from matplotlib.figure import Figure

from drumflow_base.io import atomic_open
from model import ModelError, flowing_layer_thickness, velocity_profile
from model.paper import PAPER

FLOWING = "#f4a259"
"""Shade of the flowing layer, -R < z < 0."""
CREEP = "#5b8fb9"
"""Shade of the creeping bed, z < -R."""
PAPER_STYLE = {"color": "0.35", "ls": "--", "lw": 1.2}
"""How the paper's own curves are drawn."""


def new_figure(nrows: int = 1, ncols: int = 1, **kwargs):
    """A constrained-layout figure and its axes, as ``pyplot.subplots`` gives them."""
    fig = Figure(figsize=kwargs.pop("figsize", None), layout="constrained")
    return fig, fig.subplots(nrows, ncols, **kwargs)


def save_figure(fig, path) -> None:
    """Write `fig` as PNG to `path`, atomically."""
    with atomic_open(path, "wb") as handle:
        fig.savefig(handle, format="png", dpi=110)


def read_json(path) -> dict:
    """A JSON file as a dict."""
    return json.loads(Path(path).read_text())


def shade_regimes(ax, R, z_bottom) -> None:
    """Shade the flowing layer (-R, 0) and the creeping bed (z_bottom, -R)."""
    if R is None:
        return
    ax.axhspan(-R, 0.0, color=FLOWING, alpha=0.25, lw=0, label="flowing layer (z > -R)")
    ax.axhspan(z_bottom, -R, color=CREEP, alpha=0.15, lw=0, label="creep (z < -R)")
    ax.axhline(-R, color="k", lw=0.6, ls=":")


def paper_profile(z, H, omega):
    """The paper's Eq. 11 with its Fig. 2 gamma0 and lambda, R from Eq. 17 for this drum, or None."""
    try:
        R = flowing_layer_thickness(H=H, omega=omega, gamma0=PAPER["gamma0"])
        return velocity_profile(z, gamma0=PAPER["gamma0"], lam=PAPER["lam"], R=R), R
    except ModelError:
        return None, None
