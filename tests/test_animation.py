"""Animations of traces: frames in real time, the drawing where the angles put it, the CLI's two ways."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from PIL import Image

from orchestrator.cli import main
from orchestrator.output.animation import animate
from orchestrator.output.provenance import sidecar_scenario
from plant import PlantParams

DTYPE = [("time", "f8"), ("theta_b_deg", "f8"), ("theta_p_deg", "f8"), ("tau", "f8"), ("mode", "i4")]


def _trace(theta_b_deg, theta_p_deg, duration=1.0, step=1e-3):
    t = np.arange(0.0, duration + step / 2, step)
    rows = np.zeros(len(t), dtype=DTYPE)
    rows["time"], rows["theta_b_deg"], rows["theta_p_deg"] = t, theta_b_deg, theta_p_deg
    rows["tau"], rows["mode"] = np.sin(t), 1
    return rows


def _colour_centre(image: Image.Image, rgb, tol=40):
    """Mean (x, y) in pixels of the pixels near the colour rgb, y up."""
    a = np.asarray(image.convert("RGB")).astype(int)
    near = np.all(np.abs(a - np.array(rgb)) < tol, axis=-1)
    ys, xs = np.nonzero(near)
    assert xs.size > 20, "colour not drawn"
    return xs.mean(), a.shape[0] - ys.mean()


def test_one_frame_per_25th_of_a_second_of_the_trace(tmp_path):
    out = animate(_trace(0.0, 0.0, duration=2.0), tmp_path / "a.gif")
    with Image.open(out) as im:
        assert im.n_frames == 51 and im.info["duration"] == 40


def test_the_frame_and_the_pendulum_are_where_the_angles_put_them(tmp_path):
    blue, orange = (31, 119, 180), (255, 127, 14)   # frame, pendulum
    centres = {}
    for tb, tp in ((0.0, 0.0), (25.0, 0.0), (-25.0, 0.0), (0.0, 90.0)):
        with Image.open(animate(_trace(tb, tp, duration=0.04), tmp_path / f"{tb}_{tp}.gif")) as im:
            centres[tb, tp] = (_colour_centre(im, blue), _colour_centre(im, orange))
    (fx0, _), (px0, py0) = centres[0.0, 0.0]
    assert centres[25.0, 0.0][0][0] > fx0 + 10 and centres[-25.0, 0.0][0][0] < fx0 - 10   # the frame leans
    assert centres[25.0, 0.0][0][0] - fx0 == pytest.approx(fx0 - centres[-25.0, 0.0][0][0], abs=2)
    (_, _), (px90, py90) = centres[0.0, 90.0]
    assert px90 > px0 + 10 and py90 < py0 - 5    # the pendulum turned 90° relative to an upright frame


def test_bad_requests_are_refused(tmp_path):
    with pytest.raises(ValueError, match=".gif or an .mp4"):
        animate(_trace(0, 0), tmp_path / "a.avi")
    with pytest.raises(ValueError, match="needs time"):
        animate(np.zeros(3, dtype=[("time", "f8")]), tmp_path / "a.gif")
    if not shutil.which("ffmpeg"):
        with pytest.raises(ValueError, match="ffmpeg"):
            animate(_trace(0, 0), tmp_path / "a.mp4")
    assert not list(tmp_path.iterdir()), "nothing is left behind"


def test_run_animate_and_animate_a_result(tmp_path, capsys):
    out = tmp_path / "res"
    assert main(["run", "fig4_04_1khz", "--direct", "--quiet", "--stop-time", "0.3", "--set", "plant.l=0.9",
                 "--out", str(out), "--animate"]) == 0
    suffix = ".mp4" if shutil.which("ffmpeg") else ".gif"
    assert (out / f"fig4_04_1khz{suffix}").stat().st_size > 1000
    assert sidecar_scenario(out / "fig4_04_1khz.csv").to_setup().plant.l == 0.9   # animate reads the geometry back
    assert main(["animate", str(out / "fig4_04_1khz.csv"), "--out", str(tmp_path / "again.gif")]) == 0
    assert (tmp_path / "again.gif").is_file()
    # a trace of another tool without a sidecar: drawn with Table 2.1, said on stderr
    (tmp_path / "other.csv").write_text("time,theta_b,theta_p\n0,0.1,0.2\n0.1,0.1,0.3\n")
    capsys.readouterr()
    assert main(["animate", str(tmp_path / "other.csv")]) == 0
    assert "Table 2.1" in capsys.readouterr().err and sidecar_scenario(tmp_path / "other.csv") is None
    assert PlantParams().l == 0.72


def test_every_text_reads_at_the_written_resolution(tmp_path):
    """fontsize × dpi / 72 ≥ 10 px for every text of the frame, at the size the file is written."""
    from matplotlib.text import Text

    from orchestrator.output.animation import DPI, FIGSIZE, scene, text_px

    fig, draw, _ = scene(_trace(10.0, 5.0), title="fig4_04_1khz")
    draw(0, 4.0)
    texts = [t for t in fig.findobj(Text) if t.get_text()]
    assert len(texts) >= 6, [t.get_text() for t in texts]   # title, time, mode, speed, torque bar, legend
    smallest = min(text_px(t.get_fontsize(), fig.dpi) for t in texts)
    assert smallest >= 10.0, smallest
    assert text_px(8.0, 72) == pytest.approx(8.0)
    with Image.open(animate(_trace(0.0, 0.0, duration=0.04), tmp_path / "a.gif")) as im:
        assert im.size == (round(FIGSIZE[0] * DPI), round(FIGSIZE[1] * DPI))


def test_a_legend_names_the_stops_of_the_run_plant():
    import math

    from orchestrator.output.animation import scene

    fig, _, _ = scene(_trace(0.0, 0.0), PlantParams(theta_b_lim=math.radians(25.0)))
    texts = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert texts == ["bicycle's stops ±25°", "pendulum's stops ±110° (on the frame)"]


def _settling(duration=5.0, moving=1.0):
    """θb swings for ``moving`` s, then nothing moves to ``duration``."""
    rows = _trace(0.0, 0.0, duration=duration)
    t = rows["time"]
    rows["theta_b_deg"] = np.where(t < moving, 10.0 * np.sin(2 * np.pi * t), 0.0)
    rows["tau"] = np.where(t < moving, np.cos(2 * np.pi * t), 0.0)
    return rows


def test_a_quiet_stretch_plays_four_times_faster_and_says_so(tmp_path):
    from orchestrator.output.animation import QUIET_SPEED, is_quiet, scene, schedule

    rows = _settling()
    assert is_quiet(rows, 1.0) and not is_quiet(rows, 0.5) and not is_quiet(rows, 4.5), "4.5 s: the trace ends"
    frames, speeds = schedule(rows)
    t = rows["time"][frames]
    quiet = (t > 0.99) & (t < 3.99)
    assert np.all(speeds[quiet] == QUIET_SPEED) and np.all(speeds[~quiet] == 1.0)
    assert len(frames) == 25 + 19 + 25, "the first and the last second in real time, the 3 s between at ×4"
    assert np.diff(t[quiet]) == pytest.approx(QUIET_SPEED / 25, abs=1.01e-3)   # to the 1 ms rows
    assert len(schedule(rows, quiet_speed=1.0)[0]) == 126
    fig, draw, _ = scene(rows)
    texts = {a.get_text() for a in draw(frames[quiet][0], speeds[quiet][0]) if hasattr(a, "get_text")}
    assert "×4" in texts
    assert "×4" not in {a.get_text() for a in draw(0, 1.0) if hasattr(a, "get_text")}
    with Image.open(animate(rows, tmp_path / "a.gif", fps=5)) as im:   # the file has the schedule's frames
        assert im.n_frames == len(schedule(rows, fps=5)[0]) == 5 + 4 + 5


def test_a_run_of_a_scenario_file_is_animated_with_that_file_s_geometry(tmp_path):
    """A run from a .toml path (not a shipped name) keeps its geometry for `animate`: the sidecar's recorded
    file is read, not the shipped scenario of the same name."""
    own = tmp_path / "fig4_04_1khz.toml"   # the shipped name, another pendulum length
    own.write_text('base = "fig4_04_1khz"\ntitle = "longer frame"\n\n[plant]\nl = 0.95\n')
    out = tmp_path / "res"
    assert main(["run", str(own), "--direct", "--quiet", "--stop-time", "0.1", "--out", str(out)]) == 0
    assert sidecar_scenario(out / "fig4_04_1khz.csv").to_setup().plant.l == 0.95
    own.unlink()   # the file gone: the recorded name's shipped scenario
    assert sidecar_scenario(out / "fig4_04_1khz.csv").to_setup().plant.l == PlantParams().l
