"""An animation of a trace: the bicycle frame and the pendulum drawn to scale as in the thesis's Fig. 3.2.

The ground joint is at the origin and the frame (length l) leans by θb from the vertical, positive to
the right (heights as in Eq. 3.2c-d; the figure's text does not fix the side). The pendulum
hangs from the frame's top at θp relative to it: its rod reaches r_p, where its mass is drawn. Both
stops are drawn: the frame's ±θb_lim from the ground joint, and the pendulum's ±θp_lim from the frame,
turning with it. Beside them: the time, a bar of the joint torque and the Supervisor's mode.
The stretches where nothing moves (the drawing, the torque bar and the mode stay as they are for
``QUIET_WINDOW`` seconds) play ``QUIET_SPEED`` times faster, the speed shown on the frame.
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
#: the written frame: size [in] and resolution [dots per inch]
FIGSIZE = (6.4, 4.0)
DPI = 100
#: font sizes [pt] of the time, the mode and the speed, and of the title, the torque bar's and the legend's
FONTSIZE = 10.0
SMALL_FONTSIZE = 8.0
#: how much faster a quiet stretch plays
QUIET_SPEED = 4.0
#: a stretch is quiet when over this long [s] both angles move less than QUIET_ANGLE_DEG, the torque less
#: than QUIET_TORQUE of the full bar and the mode not at all; the last such stretch plays in real time
QUIET_WINDOW = 1.0
QUIET_ANGLE_DEG = 0.2
QUIET_TORQUE = 0.02


def default_suffix() -> str:
    """.mp4 when ffmpeg is on the PATH, else .gif (written by Pillow)."""
    return ".mp4" if shutil.which("ffmpeg") else ".gif"


def text_px(fontsize: float, dpi: float = DPI) -> float:
    """The height of text of ``fontsize`` points in a frame written at ``dpi``, in pixels."""
    return fontsize * dpi / 72.0


def _moving(rows: np.ndarray, tau_scale: float) -> list[np.ndarray]:
    """The signals that move the drawing, each scaled so that a change of 1 is a visible one."""
    names = rows.dtype.names
    signals = [rows["theta_b_deg"] / QUIET_ANGLE_DEG, rows["theta_p_deg"] / QUIET_ANGLE_DEG]
    if "tau" in names:
        signals.append(rows["tau"] / (QUIET_TORQUE * tau_scale))
    if "mode" in names:
        signals.append(rows["mode"].astype(float))
    return signals


def is_quiet(rows: np.ndarray, start: float, tau_scale: float = 1.0, window: float = QUIET_WINDOW) -> bool:
    """Whether nothing moves visibly from ``start`` for ``window`` seconds; False for a stretch the trace ends in.

    Parameters
    ----------
    rows : numpy.ndarray
        The trace: time, theta_b_deg, theta_p_deg; tau and mode when present.
    start : float
        The stretch's first instant [s].
    tau_scale : float
        The torque of the full bar [N m].
    window : float
        The stretch's length [s].

    Returns
    -------
    bool
    """
    time = rows["time"]
    if start + window > time[-1]:
        return False
    i, j = np.searchsorted(time, [start, start + window])
    part = rows[i:j + 1]
    return len(part) > 1 and all(np.ptp(s) < 1.0 for s in _moving(part, tau_scale))


def schedule(rows: np.ndarray, fps: float = FPS, quiet_speed: float = QUIET_SPEED,
             tau_scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The rows to draw and the speed of each frame: one frame per 1/fps s of the trace (real time), per
    quiet_speed/fps s where the trace is quiet (``is_quiet``).

    Parameters
    ----------
    rows : numpy.ndarray
        The trace.
    fps : float
        Frames per second.
    quiet_speed : float
        The speed of the quiet stretches; 1 plays everything in real time.
    tau_scale : float
        The torque of the full bar [N m].

    Returns
    -------
    (ndarray, ndarray)
        Row indices (each drawn once, in order) and the speed at each (1 or quiet_speed).
    """
    time = rows["time"]
    frames, speeds = [], []
    t = float(time[0])
    while t <= time[-1] + 0.5 / fps:
        i = int(min(np.searchsorted(time, t), len(time) - 1))
        speed = quiet_speed if quiet_speed > 1.0 and is_quiet(rows, t, tau_scale) else 1.0
        if not frames or i != frames[-1]:
            frames.append(i)
            speeds.append(speed)
        t += speed / fps
    return np.array(frames), np.array(speeds)


def _write_gif(fig, draw, frames, fps: float, path: Path) -> None:
    """Each frame drawn once and kept as a palette image; Pillow writes them as one looping GIF. What does not
    move is drawn once; each frame redraws only the artists ``draw`` returns on it."""
    from PIL import Image

    for artist in draw(frames[0]):
        artist.set_animated(True)
    fig.canvas.draw()
    still = fig.canvas.copy_from_bbox(fig.bbox)
    images = []
    for i in frames:
        fig.canvas.restore_region(still)
        for artist in draw(i):
            fig.draw_artist(artist)
        rgb = Image.fromarray(np.asarray(fig.canvas.buffer_rgba())[..., :3])
        images.append(rgb.quantize(colors=64, method=Image.Quantize.FASTOCTREE))
    images[0].save(path, save_all=True, append_images=images[1:], duration=round(1000.0 / fps), loop=0)


def animate(rows: np.ndarray, path: Path, params: PlantParams | None = None, title: str = "",
            fps: float = FPS, quiet_speed: float = QUIET_SPEED) -> Path:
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
    quiet_speed : float
        How much faster the quiet stretches play (``schedule``); 1: all in real time.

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
    fig, draw, tau_scale = scene(rows, params, title)
    frames, speeds = schedule(rows, fps, quiet_speed, tau_scale)
    speed_of = dict(zip(frames.tolist(), speeds.tolist(), strict=True))

    def draw_at(i):
        return draw(i, speed_of[i])

    def write(tmp: Path) -> None:
        if path.suffix == ".gif":
            _write_gif(fig, draw_at, frames, fps, tmp)
        else:
            FuncAnimation(fig, draw_at, frames=frames, blit=False).save(tmp, writer=FFMpegWriter(fps=fps))

    try:
        return write_atomically(path, write)
    finally:
        plt.close(fig)


def _draw_still(ax, p: PlantParams, title: str, tau_label: str) -> None:
    """What does not move on the animation's axes: the ground, the bicycle's stops, the legend and the torque
    bar's track with its label (empty without a torque)."""
    from matplotlib.lines import Line2D

    reach = p.l + p.r_p
    ax.set_xlim(-1.15 * reach, 1.15 * reach)
    ax.set_ylim(-0.3 * reach, 1.25 * reach)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    if title:
        ax.set_title(title, fontsize=SMALL_FONTSIZE)
    ax.axhline(0.0, color="0.3", lw=2)
    for side in (-1.0, 1.0):   # the frame's stops, from the ground joint
        a = side * p.theta_b_lim
        ax.plot([0.0, 1.1 * p.l * math.sin(a)], [0.0, 1.1 * p.l * math.cos(a)], color="0.6", ls="--", lw=1)
    ax.legend([Line2D([], [], color="0.6", ls="--", lw=1), Line2D([], [], color="tab:red", ls=":", lw=1)],
              [f"bicycle's stops ±{math.degrees(p.theta_b_lim):g}°",
               f"pendulum's stops ±{math.degrees(p.theta_p_lim):g}° (on the frame)"],
              loc="lower center", ncol=2, fontsize=SMALL_FONTSIZE, frameon=False)
    ax.plot([-0.5 * reach, 0.5 * reach], [1.15 * reach] * 2, color="0.85", lw=6)
    ax.text(0.0, 1.19 * reach, tau_label, ha="center", fontsize=SMALL_FONTSIZE)


def _moving_parts(ax) -> tuple:
    """The artists a frame sets, empty: the frame, the rod, the bob, the pendulum's two stops, the clock, the mode,
    the speed-up and the torque bar."""
    frame_line, = ax.plot([], [], color="tab:blue", lw=4, solid_capstyle="round")
    rod_line, = ax.plot([], [], color="tab:orange", lw=2)
    bob, = ax.plot([], [], "o", color="tab:orange", ms=10)
    stop_lines = [ax.plot([], [], color="tab:red", ls=":", lw=1)[0] for _ in range(2)]
    clock = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=FONTSIZE)
    mode_text = ax.text(0.98, 0.97, "", transform=ax.transAxes, va="top", ha="right", fontsize=FONTSIZE)
    speed_text = ax.text(0.98, 0.86, "", transform=ax.transAxes, va="top", ha="right", fontsize=FONTSIZE,
                         fontweight="bold", color="tab:purple")
    bar, = ax.plot([], [], color="tab:green", lw=6)
    return frame_line, rod_line, bob, stop_lines, clock, mode_text, speed_text, bar


def scene(rows: np.ndarray, params: PlantParams | None = None, title: str = ""):
    """The animation's figure and a function drawing a row on it.

    Parameters
    ----------
    rows : numpy.ndarray
        The trace (``animate``).
    params : PlantParams, optional
        The geometry and the stops; Table 2.1 when None.
    title : str
        A line above the drawing.

    Returns
    -------
    (matplotlib.figure.Figure, callable, float)
        The figure (``FIGSIZE`` at ``DPI``), ``draw(i, speed)`` drawing row i with the speed it plays at,
        and the torque of the full bar [N m].

    Raises
    ------
    ValueError
        Rows without time and angles.
    """
    import matplotlib.pyplot as plt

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
    fig, ax = plt.subplots(figsize=FIGSIZE, dpi=DPI)
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.02, top=0.92 if title else 0.98)
    _draw_still(ax, p, title, f"τ (full bar {tau_scale:.0f} N m)" if tau is not None else "")
    frame_line, rod_line, bob, stop_lines, clock, mode_text, speed_text, bar = _moving_parts(ax)

    def draw(i, speed=1.0):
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
        speed_text.set_text(f"×{speed:g}" if speed != 1.0 else "")
        if mode is not None:
            mode_text.set_text(MODE_NAMES.get(int(mode[i]), f"mode {int(mode[i])}"))
        if tau is not None:
            bar.set_data([0.0, 0.5 * reach * tau[i] / tau_scale], [1.15 * reach] * 2)
        return frame_line, rod_line, bob, *stop_lines, clock, mode_text, speed_text, bar

    return fig, draw, tau_scale
