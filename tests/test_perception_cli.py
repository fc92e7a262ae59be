"""ebvs-perceive: a recording in, an MP4 of the perception layers out."""

import cv2
import numpy as np
import pytest

from ebvs_gym.perception.cli import main
from ebvs_gym.testing import Trajectory, polygon_events, regular_polygon


@pytest.fixture(scope="module")
def stream():
    return polygon_events(regular_polygon(4, 25, 0.3), Trajectory((80.0, 70.0), (50.0, 20.0)), 0.35)


def read_video(path):
    cap = cv2.VideoCapture(str(path))
    frames = []
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        frames.append(frame)
    cap.release()
    return frames


def save(path, ev, **size):
    np.savez(path, t=ev["t"], x=ev["x"], y=ev["y"], p=ev["p"], **size)


def test_writes_one_frame_per_window(tmp_path, stream, capsys):
    rec, out = tmp_path / "rec.npz", tmp_path / "out.mp4"
    save(rec, stream, width=240, height=180)
    assert main([str(rec), "--out", str(out), "--window-ms", "50", "--scale", "1"]) == 0
    frames = read_video(out)
    span = stream["t"][-1] - stream["t"][0]
    assert len(frames) == span // 50_000 + 1
    assert frames[0].shape == (180, 3 * 240, 3)
    assert frames[-1][:, :240].any()  # the event frame has events
    assert "N_switch=" in capsys.readouterr().out


def test_sensor_size_from_the_flag(tmp_path, stream, capsys):
    rec, out = tmp_path / "bare.npz", tmp_path / "bare.mp4"
    save(rec, stream)
    assert main([str(rec), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "pass --sensor-size W H" in err and "sensor_size=" not in err
    assert main([str(rec), "--out", str(out), "--sensor-size", "240", "180"]) == 0
    assert read_video(out)[0].shape == (2 * 180, 2 * 3 * 240, 3)


def test_bad_config_and_arguments(tmp_path, stream, capsys):
    rec, out = tmp_path / "rec.npz", tmp_path / "out.mp4"
    save(rec, stream, width=240, height=180)
    cfg = tmp_path / "p.yaml"
    cfg.write_text("heatmap:\n  alhpa: 0.2\n")
    assert main([str(rec), "--out", str(out), "--config", str(cfg)]) == 2
    assert "alhpa" in capsys.readouterr().err
    assert main([str(rec), "--out", str(out), "--window-ms", "0"]) == 2
    assert main([str(tmp_path / "missing.npz"), "--out", str(out)]) == 2
    cfg.write_text("detector:\n  name: luvharris\n")
    assert main([str(rec), "--out", str(out), "--config", str(cfg)]) == 0
