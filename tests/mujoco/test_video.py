"""Videos, rendered off screen (skipped where MuJoCo cannot render off screen)."""

import numpy as np
import pytest

pytest.importorskip("mujoco")

import fosmc
from fosmc import control, robots, scenarios
from fosmc.cli import main
from fosmc.mujoco import render


def simulate(*args, **kwargs):
    """``fosmc.simulate`` on the MuJoCo engine."""
    return fosmc.simulate(*args, engine="mujoco", **kwargs)


PUMA = robots.puma560_corke(3)


@pytest.fixture(scope="module")
def run():
    sc = scenarios.joint_sinusoid(3, horizon=0.4, initial_error=0.5)
    return simulate(PUMA, control.get("ComputedTorquePD").paper(), sc)


def _frames(path):
    from PIL import Image

    with Image.open(path) as im:
        out = []
        for k in range(im.n_frames):
            im.seek(k)
            out.append(np.asarray(im.convert("RGB"), dtype=float))
    return out


def _render(*args, **kwargs):
    try:
        return render(*args, **kwargs)
    except RuntimeError as exc:
        if "cannot render off screen" in str(exc):
            pytest.skip(str(exc))
        raise


def _green(frame):
    r, g, b = frame[..., 0], frame[..., 1], frame[..., 2]
    return int(np.sum((g > r + 40) & (g > b + 25)))


def test_gif_shows_the_arm_moving_and_its_reference_ghost(run, tmp_path):
    path = _render(PUMA, run, tmp_path / "arm.gif", fps=10, width=160, height=120)
    frames = _frames(path)
    assert len(frames) == 5  # t = 0, 0.1, ..., 0.4 s
    assert frames[0].shape == (120, 160, 3)
    assert np.max(np.abs(frames[0] - frames[-1])) > 50  # the arm moved
    plain = _frames(_render(PUMA, run, tmp_path / "plain.gif", fps=10, width=160, height=120,
                            ghost=False))  # fmt: skip
    assert _green(frames[0]) > 20 and _green(plain[0]) == 0


def test_bad_video_arguments(run, tmp_path):
    with pytest.raises(ValueError, match=r"must be one of \.gif, \.mp4"):
        render(PUMA, run, tmp_path / "arm.avi")
    with pytest.raises(ValueError, match="the result has 3 joints, the model 6"):
        render(robots.puma560_corke(6), run, tmp_path / "arm.gif")
    with pytest.raises(TypeError, match="result must be"):
        render(PUMA, "run", tmp_path / "arm.gif")


def test_cli_video(tmp_path, capsys):
    gif = tmp_path / "run.gif"
    code = main(["simulate", "--robot", "puma560", "--engine", "mujoco", "--horizon", "0.1",
                 "--controller", "ComputedTorquePD", "--video", str(gif)])  # fmt: skip
    if code != 0 and "cannot render off screen" in capsys.readouterr().err:
        pytest.skip("no off-screen rendering here")
    assert code == 0 and len(_frames(gif)) == 3


def test_mp4_has_the_frames_asked_for(run, tmp_path):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    path = _render(PUMA, run, tmp_path / "arm.mp4", fps=10, width=160, height=120)
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(path))
    assert frames == 5 and seconds == pytest.approx(0.5)
