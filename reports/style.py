"""The one figure style of the docs: headless matplotlib, the rcParams, the quantities
and units on the axes, and captions.

Every figure the reports draw takes its look from here, so the figures of the seed
papers' checks and the comparison figures read alike:

* :func:`pyplot` selects the headless Agg backend and applies :data:`RC`;
* :func:`quantity` names a signal or a metric in words with its unit, the units from
  the env's own definitions where they are machine-readable (the episode metrics,
  ``suspension_env.envs.rewards.METRICS``) and otherwise from the signal conventions of
  ``suspension_env.physics.model.OUTPUT_DOC`` (SI; lengths shown in mm and angles in
  mrad, the size of a car's motions); :func:`axis_label` writes it as
  ``"heave acceleration z_acc [m/s^2]"``;
* :data:`REFERENCE` is how the passive car (or any reference) is drawn beneath the
  others, :data:`BAND` how a spread (over seeds, a frequency band) is shaded; every
  band carries a label for the legend;
* :func:`caption` puts a caption under a figure (what the lines and bands are, where a
  legend has no room for it), :func:`save` writes and closes it.

Needs matplotlib (the ``plot`` extra).
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from types import ModuleType
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: the rcParams of every figure
RC = {
    "figure.dpi": 100,
    "savefig.dpi": 110,
    "savefig.bbox": "tight",
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "legend.framealpha": 0.85,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.6,
    "lines.linewidth": 1.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
}
#: a reference curve drawn beneath the others (the passive car)
REFERENCE = {"color": "0.45", "linewidth": 1.0, "linestyle": "-", "zorder": 1}
#: a shaded band (a spread over seeds, a frequency band): light, behind the lines
BAND = {"alpha": 0.2, "linewidth": 0, "zorder": 0}
#: a horizontal level (a baseline's score)
LEVEL = {"color": "k", "linewidth": 1.0, "linestyle": "--"}
#: ISO 2631-1's most sensitive band of the Wk weighting for vertical vibration [Hz]
WK_BAND_HZ = (4.0, 8.0)
#: the ``gid`` of a caption's text (what a test looks for)
CAPTION_GID = "caption"


def pyplot() -> ModuleType:
    """``matplotlib.pyplot`` on the headless Agg backend with :data:`RC` applied (an
    ``ImportError`` naming the ``plot`` extra where matplotlib is missing)."""
    try:
        import matplotlib
    except ImportError as exc:
        raise ImportError("the figures need matplotlib: pip install "
                          "'suspension_env[plot]'") from exc
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.rcParams.update(RC)
    return plt


@dataclass(frozen=True)
class Quantity:
    """A signal or metric as an axis shows it: ``label`` in words, its SI ``unit``, the
    unit ``shown`` on the axis and the ``factor`` from the SI value to the shown one."""

    label: str
    unit: str
    shown: str
    factor: float = 1.0


#: signal name patterns -> (words, SI unit, unit shown, factor); ``{0}`` is the match's
#: first group (a corner number or a body coordinate).  The conventions of
#: ``suspension_env.physics.model.OUTPUT_DOC``: lengths [m], angles [rad], forces [N].
_SIGNALS = (
    (r"t", ("time", "s", "s", 1.0)),
    (r"z", ("body heave", "m", "mm", 1e3)),
    (r"(pitch|roll)", ("body {0}", "rad", "mrad", 1e3)),
    (r"z_vel", ("heave velocity", "m/s", "m/s", 1.0)),
    (r"(pitch|roll)_vel", ("{0} rate", "rad/s", "rad/s", 1.0)),
    (r"z_acc", ("heave acceleration", "m/s^2", "m/s^2", 1.0)),
    (r"z_acc_wk", ("Wk-weighted heave acceleration", "m/s^2", "m/s^2", 1.0)),
    (r"(pitch|roll)_acc", ("{0} acceleration", "rad/s^2", "rad/s^2", 1.0)),
    (r"zu(\d+)", ("wheel {0} height", "m", "mm", 1e3)),
    (r"zu(\d+)_vel", ("wheel {0} velocity", "m/s", "m/s", 1.0)),
    (r"zu(\d+)_acc", ("wheel {0} acceleration", "m/s^2", "m/s^2", 1.0)),
    (r"zs(\d+)", ("body height above corner {0}", "m", "mm", 1e3)),
    (r"zs(\d+)_vel", ("body velocity above corner {0}", "m/s", "m/s", 1.0)),
    (r"zs(\d+)_acc", ("body acceleration above corner {0}", "m/s^2", "m/s^2", 1.0)),
    (r"zr(\d+)", ("road height under wheel {0}", "m", "mm", 1e3)),
    (r"defl(\d+)", ("strut deflection {0}", "m", "mm", 1e3)),
    (r"defl(\d+)_vel", ("strut velocity {0}", "m/s", "m/s", 1.0)),
    (r"tire(\d+)", ("tire deflection {0}", "m", "mm", 1e3)),
    (r"tire_force(\d+)", ("dynamic tire load {0}", "N", "N", 1.0)),
    (r"Fa(\d+)", ("actuator force {0}", "N", "N", 1.0)),
    (r"F(\d+)", ("MR damper lag force {0}", "N", "N", 1.0)),
    (r"i(\d+)", ("motor current {0}", "A", "A", 1.0)),
    (r"e(\d+)", ("Sharp actuator extension {0}", "m", "mm", 1e3)),
    (r"e(\d+)_vel", ("Sharp actuator extension rate {0}", "m/s", "m/s", 1.0)),
)


def quantity(name: str) -> Quantity:
    """The quantity of a signal (``"z_acc"``, ``"Fa1"``, ``"defl2"``) or an episode
    metric (``"a_w"``, ``"travel_peak"``: ``METRICS``' own unit); a ``KeyError`` naming
    the signal where it has none, so a figure never shows a bare name."""
    from suspension_env.envs.rewards import METRICS
    for m in METRICS:
        if m.name == name:
            return Quantity(m.definition, m.unit, m.unit)
    for pattern, (label, unit, shown, factor) in _SIGNALS:
        hit = re.fullmatch(pattern, name)
        if hit:
            return Quantity(label.format(*hit.groups()), unit, shown, factor)
    raise KeyError(f"no unit for the signal {name!r}: add its pattern to "
                   "reports.style._SIGNALS (SI, as suspension_env.physics.model.OUTPUT_DOC "
                   "defines the signals)")


def axis_label(name: str, prefix: str = "") -> str:
    """``"<prefix><words> <name> [<unit shown>]"`` for a signal or metric."""
    q = quantity(name)
    return f"{prefix}{q.label} {name} [{q.shown}]"


def psd_unit(name: str) -> str:
    """The unit of a one-sided power spectral density of a signal: ``(unit)^2/Hz``."""
    return f"({quantity(name).unit})^2/Hz"


def caption(fig: Figure, text: str) -> None:
    """A caption under the figure ``fig`` (saved with it: the bounding box is tight)."""
    fig.text(0.01, 0.0, text, ha="left", va="top", wrap=True, fontsize=8, gid=CAPTION_GID)


def save(fig: Figure, path: str | os.PathLike) -> str:
    """Write ``fig`` to ``path`` (with :data:`RC`'s resolution; its folder made when
    missing, as for a new env id's first figure) and close it; returns the path as a
    string."""
    os.makedirs(os.path.dirname(os.fspath(path)) or ".", exist_ok=True)
    fig.savefig(path)
    pyplot().close(fig)
    return os.fspath(path)


__all__ = ["BAND", "CAPTION_GID", "LEVEL", "RC", "REFERENCE", "WK_BAND_HZ", "Quantity",
           "axis_label", "caption", "psd_unit", "pyplot", "quantity", "save"]
