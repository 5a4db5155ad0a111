"""grainflow.correlate and grainflow.synthesise: a synthetic pair of known subpixel shift
through the engine, its bias and scatter in px, and the errors of bad arguments."""
import numpy as np
import pytest

import grainflow

UX, UY = 0.37, -0.23  # px per frame: subpixel, where a peak fit alone locks


def pair(**camera):
    s = grainflow.synthesise(frames=2, width=256, height=256, ux=UX, uy=UY, **camera)
    return s["images"][0], s["images"][1], s


def errors(r):
    valid = r["status"] == 0
    return r["u"][valid] - UX, r["v"][valid] - UY, valid


def test_synthesise_truth_and_images():
    ref, tgt, s = pair()
    assert ref.dtype == np.uint8 and ref.shape == (256, 256)
    assert s["units"]["u"] == "px"
    assert np.all(s["u"][1] == UX) and np.all(s["v"][1] == UY)
    assert np.all(s["u"][0] == 0)
    assert ref.std() > 20  # a speckle pattern, not a flat image
    deep = grainflow.synthesise(frames=1, width=64, height=64, bit_depth=16)["images"]
    assert deep.dtype == np.uint16 and deep.max() > 255
    rotated = grainflow.synthesise(frames=3, width=64, height=64, motion="rotation", angle=1.0,
                                   points=[[63.0, 31.5]])
    # A point 31.5 px right of the centre (31.5, 31.5), turned 2 degrees counter-clockwise
    # on screen (y down): up by 31.5 sin 2 deg.
    assert rotated["points_v"][2, 0] == pytest.approx(-31.5 * np.sin(np.radians(2)), abs=1e-9)


def test_icgn_bias_and_scatter_noise_free():
    ref, tgt, _ = pair()
    r = grainflow.correlate(ref, tgt, facet=31, step=16)
    du, dv, valid = errors(r)
    print(f"IC-GN, noise-free: {valid.sum()} valid facets of {valid.size}; "
          f"bias u {du.mean():+.5f} v {dv.mean():+.5f} px, std u {du.std():.5f} "
          f"v {dv.std():.5f} px")
    assert valid.sum() >= 0.8 * valid.size
    assert abs(du.mean()) < 0.01 and abs(dv.mean()) < 0.01
    assert du.std() < 0.01 and dv.std() < 0.01
    assert r["units"]["u"] == "px" and r["units"]["sigma_u"] == "px"
    assert r["x"].shape == r["u"].shape == (r["u"].shape[0], r["u"].shape[1])
    # Facet centres: a 31 px facet starting at 0 is centred on pixel 15, then every 16 px.
    assert r["x"][0, 0] == 15 and r["x"][0, 1] == 31 and r["y"][1, 0] == 31


def test_peak_fit_alone_is_biased_and_icgn_removes_it():
    ref, tgt, _ = pair()
    fit = grainflow.correlate(ref, tgt, facet=31, step=16, refine="none", subpixel="parabolic")
    icgn = grainflow.correlate(ref, tgt, facet=31, step=16)
    fit_err = np.abs(errors(fit)[0]).mean()
    icgn_err = np.abs(errors(icgn)[0]).mean()
    print(f"mean |error| of u: parabolic peak fit {fit_err:.4f} px, IC-GN {icgn_err:.5f} px")
    assert "sigma_u" not in fit
    assert fit_err > 0.01  # peak locking at a 0.37 px shift
    assert icgn_err < fit_err / 5


def test_noise_uncertainty_and_integration_matrix():
    ref, tgt, _ = pair(noise=0.02)
    r = grainflow.correlate(ref, tgt, facet=31, step=8)
    du, dv, valid = errors(r)
    sigma = np.median(r["sigma_u"][valid])
    print(f"2 % noise: std u {du.std():.4f} px, median sigma_u {sigma:.4f} px, "
          f"noise level {r['noise_level']:.2f} grey levels")
    assert abs(du.mean()) < 0.01
    assert 0.6 < du.std() / sigma < 1.6  # sigma_u says how large the scatter is
    assert r["noise_level"] == pytest.approx(0.02 * 255, rel=0.25)
    smoothed = grainflow.correlate(ref, tgt, facet=31, step=8, integration_k=3)
    su = errors(smoothed)[0]
    assert su.std() < du.std()


def test_image_types_agree():
    ref, tgt, _ = pair()
    as_uint8 = grainflow.correlate(ref, tgt, facet=31, step=32)
    as_float = grainflow.correlate(ref.astype(np.float32), tgt.astype(np.float64), facet=31,
                                   step=32)
    np.testing.assert_array_equal(as_uint8["u"], as_float["u"])
    np.testing.assert_array_equal(as_uint8["status"], as_float["status"])


def test_mask_and_roi():
    ref, tgt, _ = pair()
    mask = np.zeros(ref.shape, dtype=bool)
    mask[:, :128] = True
    r = grainflow.correlate(ref, tgt, facet=31, step=16, mask=mask)
    masked = r["status"] == 1
    assert masked[:, -1].all() and not masked[:, 0].any()
    roi = grainflow.correlate(ref, tgt, facet=31, step=16, roi=(0, 0, 128, 64))
    assert roi["u"].shape == (3, 7)


def test_bad_arguments_name_what_is_wrong():
    ref, tgt, _ = pair()
    with pytest.raises(ValueError, match="step"):
        grainflow.correlate(ref, tgt, step=0)
    with pytest.raises(ValueError, match="integration_k"):
        grainflow.correlate(ref, tgt, integration_k=2)
    with pytest.raises(ValueError, match="differ in size"):
        grainflow.correlate(ref, tgt[:100])
    with pytest.raises(ValueError, match="int8|uint8, uint16"):
        grainflow.correlate(ref.astype(np.int8), tgt)
    with pytest.raises(ValueError, match="2-D"):
        grainflow.correlate(ref[None], tgt[None])
    with pytest.raises(grainflow.ConfigError, match="bicubic"):
        grainflow.correlate(ref, tgt, subpixel="bicubic")
    with pytest.raises(ValueError, match="NaN"):
        bad = ref.astype(np.float32)
        bad[3, 3] = np.nan
        grainflow.correlate(bad, tgt)
    with pytest.raises(ValueError, match="bit_depth"):
        grainflow.synthesise(bit_depth=12)
    with pytest.raises(grainflow.ConfigError, match="spiral"):
        grainflow.synthesise(motion="spiral")
