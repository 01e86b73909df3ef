"""An animation of a trace: the bicycle frame and the pendulum drawn to scale as in the thesis's Fig. 3.2.

The ground joint is at the origin and the frame (length l) leans by θb from the vertical, positive to
the right (heights as in Eq. 3.2c-d; the figure's text does not fix the side). The pendulum
hangs from the frame's top at θp relative to it: its rod reaches r_p, where its mass is drawn. Both
stops are drawn: the frame's ±θb_lim from the ground joint, and the pendulum's ±θp_lim from the frame,
turning with it. Beside them: the time, a bar of the joint torque and the Supervisor's mode.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np

from controller import MODE_BALANCE, MODE_SWING_UP_1, MODE_SWING_UP_2
from plant import PlantParams

from .recording import write_atomically

MODE_NAMES = {0: "", MODE_SWING_UP_1: "swing-up", MODE_SWING_UP_2: "swing-up, law 2", MODE_BALANCE: "balance (LQR)"}
#: frames per second of the animation
FPS = 25


def default_suffix() -> str:
    """.mp4 when ffmpeg is on the PATH, else .gif (written by Pillow)."""
    return ".mp4" if shutil.which("ffmpeg") else ".gif"


def _frames(time: np.ndarray, fps: float) -> np.ndarray:
    """The row indices nearest to t = 0, 1/fps, 2/fps, … up to the end."""
    instants = np.arange(time[0], time[-1] + 0.5 / fps, 1.0 / fps)
    return np.unique(np.clip(np.searchsorted(time, instants), 0, len(time) - 1))


def _write_gif(fig, draw, frames, fps: float, path: Path) -> None:
    """Each frame drawn once and kept as a palette image; Pillow writes them as one looping GIF."""
    from PIL import Image

    images = []
    for i in frames:
        draw(i)
        fig.canvas.draw()
        rgb = Image.fromarray(np.asarray(fig.canvas.buffer_rgba())[..., :3])
        images.append(rgb.quantize(colors=64, method=Image.Quantize.MEDIANCUT))
    images[0].save(path, save_all=True, append_images=images[1:], duration=round(1000.0 / fps), loop=0)


def animate(rows: np.ndarray, path: Path, params: PlantParams | None = None, title: str = "",
            fps: float = FPS) -> Path:
    """Write an animation of a trace.

    Parameters
    ----------
    rows : numpy.ndarray
        ``simulate``'s or ``read_result``'s rows: time, theta_b_deg and theta_p_deg; tau and mode are
        drawn when present.
    path : Path
        The file: ``.gif`` (Pillow) or ``.mp4`` (needs ffmpeg).
    params : PlantParams, optional
        The geometry (l, r_p) and the stops; Table 2.1 when None.
    title : str
        A line above the drawing.
    fps : float
        Frames per second, one per 1/fps s of the trace (real time).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        A suffix other than .gif and .mp4, .mp4 without ffmpeg, or rows without time and angles.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FFMpegWriter, FuncAnimation

    path = Path(path)
    if path.suffix not in (".gif", ".mp4"):
        raise ValueError(f"an animation is a .gif or an .mp4, got {path.name!r}")
    if path.suffix == ".mp4" and not shutil.which("ffmpeg"):
        raise ValueError("an .mp4 needs ffmpeg on the PATH; write a .gif instead")
    names = rows.dtype.names or ()
    if not {"time", "theta_b_deg", "theta_p_deg"} <= set(names) or len(rows) == 0:
        raise ValueError("the trace needs time, theta_b_deg and theta_p_deg")
    p = params or PlantParams()
    time = rows["time"]
    tb, tp = np.radians(rows["theta_b_deg"]), np.radians(rows["theta_p_deg"])
    tau = rows["tau"] if "tau" in names else None
    mode = rows["mode"] if "mode" in names else None
    tau_scale = max(float(np.max(np.abs(tau))), 1e-9) if tau is not None else 1.0

    reach = p.l + p.r_p
    fig, ax = plt.subplots(figsize=(5.0, 3.2), dpi=72)
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.02, top=0.9 if title else 0.98)
    ax.set_xlim(-1.15 * reach, 1.15 * reach)
    ax.set_ylim(-0.1 * reach, 1.25 * reach)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    if title:
        ax.set_title(title, fontsize=8)
    ax.axhline(0.0, color="0.3", lw=2)
    for side in (-1.0, 1.0):   # the frame's stops, from the ground joint
        a = side * p.theta_b_lim
        ax.plot([0.0, 1.1 * p.l * math.sin(a)], [0.0, 1.1 * p.l * math.cos(a)], color="0.6", ls="--", lw=1)
    frame_line, = ax.plot([], [], color="tab:blue", lw=4, solid_capstyle="round")
    rod_line, = ax.plot([], [], color="tab:orange", lw=2)
    bob, = ax.plot([], [], "o", color="tab:orange", ms=10)
    stop_lines = [ax.plot([], [], color="tab:red", ls=":", lw=1)[0] for _ in range(2)]
    clock = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=9)
    mode_text = ax.text(0.98, 0.97, "", transform=ax.transAxes, va="top", ha="right", fontsize=9)
    ax.plot([-0.5 * reach, 0.5 * reach], [1.15 * reach] * 2, color="0.85", lw=6)   # the torque bar's track
    bar, = ax.plot([], [], color="tab:green", lw=6)
    ax.text(0.0, 1.19 * reach, f"τ (full bar {tau_scale:.0f} N m)" if tau is not None else "",
            ha="center", fontsize=7)

    def draw(i):
        top = (p.l * math.sin(tb[i]), p.l * math.cos(tb[i]))
        absolute = tb[i] + tp[i]
        mass = (top[0] + p.r_p * math.sin(absolute), top[1] + p.r_p * math.cos(absolute))
        frame_line.set_data([0.0, top[0]], [0.0, top[1]])
        rod_line.set_data([top[0], mass[0]], [top[1], mass[1]])
        bob.set_data([mass[0]], [mass[1]])
        for line, side in zip(stop_lines, (-1.0, 1.0), strict=True):
            a = tb[i] + side * p.theta_p_lim
            line.set_data([top[0], top[0] + 1.2 * p.r_p * math.sin(a)], [top[1], top[1] + 1.2 * p.r_p * math.cos(a)])
        clock.set_text(f"t = {time[i]:.2f} s")
        if mode is not None:
            mode_text.set_text(MODE_NAMES.get(int(mode[i]), f"mode {int(mode[i])}"))
        if tau is not None:
            bar.set_data([0.0, 0.5 * reach * tau[i] / tau_scale], [1.15 * reach] * 2)
        return frame_line, rod_line, bob, *stop_lines, clock, mode_text, bar

    frames = _frames(time, fps)

    def write(tmp: Path) -> None:
        if path.suffix == ".gif":
            _write_gif(fig, draw, frames, fps, tmp)
        else:
            FuncAnimation(fig, draw, frames=frames, blit=False).save(tmp, writer=FFMpegWriter(fps=fps))

    try:
        return write_atomically(path, write)
    finally:
        plt.close(fig)
