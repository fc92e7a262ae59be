"""Perception settings (the paper's defaults, strict keys) and the image-motion hint."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ebvs_gym.config import ConfigError
from ebvs_gym.perception import ImageMotion, PerceptionConfig
from ebvs_gym.perception.motion import compose_affine


def test_defaults_are_the_design_table():
    cfg = PerceptionConfig()
    assert cfg.filter.enabled
    assert (cfg.detector.name, cfg.detector.eharris.queue_size) == ("eharris", 20)
    assert (cfg.detector.eharris.threshold, cfg.detector.eharris.harris_k) == (5.0, 0.04)
    hm = cfg.heatmap
    assert (hm.alpha, hm.sigma_sq_px2, hm.window_radius_px) == (0.15, 10.0, 15)
    assert (hm.decay_rate_per_s, hm.rescale_max) == (0.6, 2.8)
    assert (hm.peak_window_px, hm.peak_threshold) == (10, 0.7)
    tr = cfg.tracking
    assert (tr.update_weight, tr.recheck_period_us, tr.recheck_threshold_px) == (0.1, 300_000, 15)
    assert tr.max_failed_checks == 3
    sv = cfg.save
    assert (sv.update_period_us, sv.contiguity_radius_px, sv.contiguity_threshold) == (
        10_000,
        2.0,
        3,
    )


def test_unknown_key_names_the_key():
    with pytest.raises(ConfigError, match="alhpa"):
        PerceptionConfig.from_dict({"heatmap": {"alhpa": 0.2}})
    with pytest.raises(ConfigError, match=r"heatmap\.alpha"):
        PerceptionConfig.from_dict({"heatmap": {"alpha": -1.0}})


def test_detector_name_is_a_choice_and_yaml_overlays(tmp_path):
    with pytest.raises(ConfigError, match="harris"):
        PerceptionConfig.from_dict({"detector": {"name": "harris"}})
    path = tmp_path / "p.yaml"
    path.write_text("detector:\n  name: luvharris\nfilter:\n  hot_pixels: [[3, 4]]\n")
    cfg = PerceptionConfig.from_yaml(path)
    assert cfg.detector.name == "luvharris"
    assert cfg.filter.hot_pixels == ((3, 4),)


def test_luvharris_kernel_must_be_odd():
    with pytest.raises(ConfigError, match="tos_kernel_size"):
        PerceptionConfig.from_dict({"detector": {"luvharris": {"tos_kernel_size": 6}}})


def test_from_twist_is_the_interaction_matrix():
    f, z, c = 243.0, 0.5, np.array([120.0, 90.0])
    twist = np.array([0.1, -0.05, 0.08, 0.0, 0.0, 0.3])
    m = ImageMotion.from_twist(twist, depth_m=z, focal_px=f, center_px=c)
    pts = np.array([[10.0, 20.0], [200.0, 150.0], [120.0, 90.0]])
    # The point-feature interaction matrix in normalised coordinates, times f.
    x, y = ((pts - c) / f).T
    vx, vy, vz, wx, wy, wz = twist
    xdot = -vx / z + x * vz / z + x * y * wx - (1 + x**2) * wy + y * wz
    ydot = -vy / z + y * vz / z + (1 + y**2) * wx - x * y * wy - x * wz
    np.testing.assert_allclose(m.velocity(pts), f * np.stack([xdot, ydot], 1), atol=1e-9)
    assert m.translation_px_per_s == (-f * 0.1 / z, f * 0.05 / z)


@pytest.mark.parametrize(
    "matrix",
    [
        ((0.4, 1.5), (-1.5, 0.4)),  # a twist's: zoom and turn, the closed form
        ((1e-7, 2e-7), (-2e-7, 1e-7)),  # the closed form's series near zero
        ((0.3, 0.2), (-0.1, -0.4)),  # any other: the exponential's series alone
        ((0.3, 0.2), (-0.2, -0.4)),  # a turn's off-diagonal but no zoom: not the closed form
        ((0.3, 0.2), (-0.1, 0.3)),  # a zoom's diagonal but no turn: nor this
        ((0.3, 0.2), (0.2, 0.3)),  # nor a symmetric one
        ((5.0, 2.0), (-1.0, -3.0)),  # the series after squarings (|A| dt = 1.4)
        ((60.0, 25.0), (-15.0, -45.0)),  # |A| dt = 17: no series of 17 terms alone converges
    ],
)
def test_flow_integrates_the_ode(matrix):
    m = ImageMotion((30.0, -12.0), matrix, (120.0, 90.0))
    p = np.array([60.0, 40.0])
    q, h = p.copy(), 1e-4  # RK4 over 0.2 s
    for _ in range(2000):
        k1 = m.velocity(q)[0]
        k2 = m.velocity(q + h / 2 * k1)[0]
        k3 = m.velocity(q + h / 2 * k2)[0]
        k4 = m.velocity(q + h * k3)[0]
        q = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    a = m.flow(0.2)
    np.testing.assert_allclose(a[:, :2] @ p + a[:, 2], q, rtol=1e-9, atol=1e-8)
    scale = np.abs(a).max()  # the large matrix's map grows by e^12
    composed = compose_affine(m.flow(0.05), m.flow(0.15))
    np.testing.assert_allclose(composed, a, rtol=0, atol=1e-12 * max(scale, 1.0))
    back = m.flow(-0.2)  # inverting loses digits as the product of both maps' sizes
    inverse = compose_affine(back, a)
    cond = max(scale * np.abs(back).max(), 1.0)
    np.testing.assert_allclose(inverse, np.eye(3)[:2], rtol=0, atol=1e-13 * cond)


def test_from_twist_keeps_the_constant_part_of_a_tilt_and_takes_any_positive_focal_length():
    f, z = 243.0, 0.5
    m = ImageMotion.from_twist(np.array([0.0, 0.0, 0.0, 0.2, -0.3, 0.0]), z, f, (120.0, 90.0))
    # At the principal point (x = y = 0) the interaction matrix gives (-wy, wx) x f.
    assert m.translation_px_per_s == (f * 0.3, f * 0.2)
    np.testing.assert_allclose(m.velocity(np.array([120.0, 90.0])), [[f * 0.3, f * 0.2]])
    small = ImageMotion.from_twist(np.array([0.1, 0, 0, 0, 0, 0.0]), z, 0.5, (0.0, 0.0))
    assert small.translation_px_per_s == (-0.5 * 0.1 / z, 0.0)


def test_a_hint_stores_plain_float_tuples_and_names_the_field_that_is_wrong():
    m = ImageMotion(np.array([1, 2]), np.array([[0.5, 0.2], [-0.2, 0.5]]), np.array([120, 90]))
    assert m.translation_px_per_s == (1.0, 2.0) and m.center_px == (120.0, 90.0)
    assert m.matrix_per_s == ((0.5, 0.2), (-0.2, 0.5))
    for field in (m.translation_px_per_s, m.center_px, *m.matrix_per_s):
        assert type(field) is tuple and all(type(v) is float for v in field)
    for kwargs, name in (
        ({"translation_px_per_s": (1.0,)}, "translation_px_per_s"),
        ({"translation_px_per_s": (0, 0), "matrix_per_s": ((1.0, 0.0),)}, "matrix_per_s"),
        ({"translation_px_per_s": (0, 0), "center_px": (1.0, np.inf)}, "center_px"),
    ):
        with pytest.raises(ValueError, match=rf"^ImageMotion\.{name} must"):
            ImageMotion(**kwargs)


def test_hints_compare_by_value_and_reject_bad_input():
    assert ImageMotion(np.array([1.0, 2.0])) == ImageMotion((1, 2))
    assert ImageMotion((0, 0)).is_zero and not ImageMotion((0, 1e-9)).is_zero
    with pytest.raises(ValueError, match="shape"):
        ImageMotion((1.0, 2.0, 3.0))
    with pytest.raises(ValueError, match="finite"):
        ImageMotion((np.nan, 0.0))
    with pytest.raises(ValueError, match=r"6 finite numbers, got \[0.0, 0.0, 0.0, 0.0, 0.0\]"):
        ImageMotion.from_twist(np.zeros(5), 0.5, 243.0, (120, 90))
    with pytest.raises(ValueError, match=r"focal_px must be positive, got 0\.0"):
        ImageMotion.from_twist(np.zeros(6), 0.5, 0.0, (120, 90))
    with pytest.raises(ValueError, match="depth_m"):
        ImageMotion.from_twist(np.zeros(6), 0.0, 243.0, (120, 90))
    with pytest.raises(ValueError, match="focal_px"):
        ImageMotion.from_twist(np.zeros(6), 0.5, -1.0, (120, 90))


def test_perception_does_not_import_the_simulator():
    root = Path(__file__).resolve().parents[1]
    code = "import sys, ebvs_gym.perception; print('mujoco' in sys.modules)"
    env = {**os.environ, "PYTHONPATH": f"{root}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
    )
    assert out.stdout.strip() == "False"
