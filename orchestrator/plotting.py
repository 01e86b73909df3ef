"""Time-response plots laid out like the thesis's figures: angles, torque, mode, motor."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np


def plot_trace(rows: np.ndarray, path: Path, title: str = "") -> Path:
    """Stacked panels sharing the time axis; the motor's current and voltage when recorded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = rows.dtype.names
    with_motor = "i_a" in names and np.any(rows["i_a"] != 0.0)
    n = 4 if with_motor else 3
    fig, axes = plt.subplots(n, 1, sharex=True, figsize=(8, 2.2 * n), constrained_layout=True)
    t = rows["time"]
    ax = axes[0]
    ax.plot(t, rows["theta_b_deg"], label=r"$\theta_b$")
    ax.plot(t, rows["theta_p_deg"], label=r"$\theta_p$")
    ax.set_ylabel("angle [deg]")
    ax.legend(loc="upper right")
    ax = axes[1]
    ax.plot(t, rows["tau"], label=r"$\tau$")
    if np.any(rows["tau_d"] != 0.0):
        ax.plot(t, rows["tau_d"], label=r"$\tau_d$")
    ax.set_ylabel("torque [N m]")
    ax.legend(loc="upper right")
    ax = axes[2]
    ax.step(t, rows["mode"], where="post")
    ax.set_ylabel("mode")
    ax.set_yticks([1, 2, 3])
    ax.set_yticklabels(["swing-up", "Lai 2", "LQR"])
    if with_motor:
        ax = axes[3]
        ax.plot(t, rows["i_a"], label=r"$i_a$ [A]")
        ax.plot(t, rows["v_a"], label=r"$v_a$ [V]")
        ax.set_ylabel("motor")
        ax.legend(loc="upper right")
    axes[-1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    if title:
        fit_title(fig, title)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fit_title(fig, title: str):
    """The figure's title, wrapped to lines that fit its width (about 0.6 em per character)."""
    width_pt = fig.get_figwidth() * 72.0
    fontsize = 10.0
    chars = max(20, int(width_pt / (0.6 * fontsize)))
    return fig.suptitle(textwrap.fill(title, chars), fontsize=fontsize)
