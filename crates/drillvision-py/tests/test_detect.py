"""drillvision.detect on simulator frames against the truth and against the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

import drillvision as dv
from conftest import run


def _png(path):
    """The frame as an array (decoded by the package's load_image)."""
    return dv.load_image(path)


def test_every_frame_is_detected_within_0_05_px_of_the_truth(frames):
    # README ("Accuracy against the simulator's truth"): the sub-pixel method's max error per
    # category is <= 0.025 px over 20 seeds; 0.05 px leaves room for other seeds.
    d, truth = frames
    assert len(truth) == 14
    for name, (u, v) in truth.items():
        r = dv.detect(d / name)
        err = np.hypot(r.center_px[0] - u, r.center_px[1] - v)
        assert err < 0.05, (name, r, (u, v))
        assert r.method == "saliency-snake-subpixel"
        assert 80 < r.semi_axes_px[1] <= r.semi_axes_px[0] < 160
        assert -np.pi / 2 < r.angle_rad <= np.pi / 2
        assert 0 < r.rms_px < 1
        # The centre's covariance from the robust fit: symmetric, positive, of the order of
        # the squared sub-pixel scatter (README: 0.007-0.012 px RMS per category).
        c = np.asarray(r.covariance)
        assert c.shape == (2, 2) and c[0, 1] == c[1, 0]
        assert 0 < c[0, 0] < 1e-3 and 0 < c[1, 1] < 1e-3, c


def test_an_array_gives_the_file_s_result_and_the_cli_s_bit_for_bit(frames, cli):
    d, truth = frames
    name = sorted(truth)[0]
    arr = _png(d / name)
    assert arr.shape == (966, 1296) and arr.dtype == np.uint8
    from_array = dv.detect(arr)
    from_file = dv.detect(str(d / name))
    assert from_array.to_dict() == from_file.to_dict()
    for method in dv.METHODS:
        line = json.loads(run([cli, "detect", "--format", "json", "--method", method, d / name]).stdout)
        got = dv.detect(arr, method=method).to_dict()
        for key in ("method", "center_px", "semi_axes_px", "angle_rad", "rms_px"):
            assert got[key] == line[key], (method, key)


def test_uint16_frames_and_regions(frames):
    d, truth = frames
    name = sorted(truth)[1]
    u, v = truth[name]
    arr16 = _png(d / name).astype(np.uint16) * 257  # the same frame at 16 bits full scale
    r = dv.detect(arr16)
    assert np.hypot(r.center_px[0] - u, r.center_px[1] - v) < 0.05
    region = (int(u) - 250, int(v) - 250, 500, 500)
    rr = dv.detect(arr16, region=region)
    assert np.hypot(rr.center_px[0] - u, rr.center_px[1] - v) < 0.05
    regions = dv.find_hole_regions(arr16)
    assert len(regions) == 1
    assert abs(regions[0]["approx_center_px"][0] - u) < 10


def test_configuration_keywords_reach_the_detector(frames):
    d, truth = frames
    name = sorted(truth)[0]
    a = dv.detect(d / name, subpixel_passes=1)
    b = dv.detect(d / name)
    assert a.center_px != b.center_px  # one pass less moves the fit
    assert dv.default_detector_config()["t_s"] == 96


@pytest.mark.parametrize(
    "image, kwargs, message",
    [
        (np.zeros((40, 40, 3), np.uint8), {}, "2-D"),
        (np.zeros((40, 40), np.float64), {}, "uint8 or uint16"),
        (np.zeros((40, 40), np.int32), {}, "uint8 or uint16"),
        ([[0, 1], [2, 3]], {}, "numpy array"),
        (np.zeros((40, 40), np.uint8), {"method": "canny"}, "unknown detection method"),
        (np.zeros((40, 40), np.uint8), {"t_s": 0}, "t_s"),
        (np.zeros((40, 40), np.uint8), {"eps_d_px": float("nan")}, "eps_d_px"),
        (np.zeros((40, 40), np.uint8), {"no_such_key": 1}, "no_such_key"),
        (np.zeros((40, 40), np.uint8), {"region": (30, 30, 20, 20)}, "region"),
    ],
)
def test_bad_input_raises_value_error(image, kwargs, message):
    with pytest.raises(ValueError, match=message):
        dv.detect(image, **kwargs)


def test_missing_file_raises_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError):
        dv.detect(tmp_path / "absent.png")


def test_no_hole_raises_a_detection_error_naming_why():
    with pytest.raises(dv.EmptyImageError) as e:
        dv.detect(np.full((200, 200), 128, np.uint8))
    assert isinstance(e.value, dv.DetectionError) and e.value.reason == "empty_image"
    with pytest.raises(dv.SaturatedImageError) as e:
        dv.detect(np.full((200, 200), 255, np.uint8))
    assert e.value.reason == "saturated"
    # Noise with contrast but no hole.
    rng = np.random.default_rng(3)
    with pytest.raises(dv.DetectionError) as e:
        dv.detect(rng.integers(100, 160, (200, 200)).astype(np.uint8))
    assert e.value.reason in {"no_hole", "several_candidates", "fit", "cut_by_border"}
