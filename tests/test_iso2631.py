"""ISO 2631-1 weighting and comfort quantities."""

import numpy as np
import pytest

from suspension_env.physics.iso2631 import (
    WEIGHTINGS,
    WeightingFilter,
    a_w_rms,
    comfort_label,
    mtvv,
    running_rms,
    vdv,
    weight_fft,
    weighting_response,
    weighting_sections,
    weighting_statespace,
)

# ISO 2631-1:1997, Table 3: Wk weighting factors x 1000 at the one-third-octave nominal
# frequencies (an independent source: the standard's own tabulation)
WK_TABLE = {0.1: 31.2, 0.125: 48.6, 0.16: 79.0, 0.2: 121, 0.25: 182, 0.315: 263, 0.4: 352,
            0.5: 418, 0.63: 459, 0.8: 477, 1: 482, 1.25: 484, 1.6: 494, 2: 531, 2.5: 631,
            3.15: 804, 4: 967, 5: 1039, 6.3: 1054, 8: 1036, 10: 988, 12.5: 902, 16: 768,
            20: 636, 25: 513, 31.5: 405, 40: 314, 50: 246, 63: 186, 80: 132, 100: 88.7,
            125: 54.0, 160: 28.5, 200: 15.2, 250: 7.9, 315: 3.98, 400: 1.95}


def test_wk_matches_iso2631_table3():
    f = np.array(list(WK_TABLE))
    table = np.array(list(WK_TABLE.values())) / 1000
    got = np.abs(weighting_response(f, "Wk"))
    assert got == pytest.approx(table, rel=0.006)  # table is rounded to 3 digits


@pytest.mark.parametrize("w", sorted(WEIGHTINGS))
def test_sections_and_statespace_equal_the_product_formula(w):
    f = np.geomspace(0.01, 500, 300)
    s = 2j * np.pi * f
    prod = np.ones_like(s)
    for num, den in weighting_sections(w):
        prod *= np.polyval(num, s) / np.polyval(den, s)
    ref = weighting_response(f, w)
    assert prod == pytest.approx(ref, rel=1e-10)
    A, B, C, D = weighting_statespace(w)
    ss = np.array([(C @ np.linalg.solve(si * np.eye(A.shape[0]) - A, B) + D)[0, 0] for si in s])
    assert ss == pytest.approx(ref, rel=1e-8)


def test_wd_and_wf_shapes():
    # Wd: flat ~1 at 1 Hz, -20 dB/decade above the 2 Hz transition
    assert abs(weighting_response(1.0, "Wd")) == pytest.approx(1.0, abs=0.02)
    r = abs(weighting_response(40.0, "Wd")) / abs(weighting_response(20.0, "Wd"))
    assert r == pytest.approx(0.5, rel=0.03)
    # Wf peaks in the motion-sickness band around 0.1-0.2 Hz
    f = np.geomspace(0.01, 10, 2000)
    assert 0.08 < f[np.argmax(np.abs(weighting_response(f, "Wf")))] < 0.3
    with pytest.raises(ValueError, match="unknown ISO 2631 weighting"):
        weighting_response(1.0, "Wz")


@pytest.mark.parametrize("fs", [50.0, 100.0, 200.0, 500.0, 1000.0, 4000.0])
@pytest.mark.parametrize("w", ["Wk", "Wd"])
def test_discrete_filter_accurate_at_the_sample_rate(fs, w):
    filt = WeightingFilter(fs, w)
    assert filt.max_error < 0.013
    # a bilinear transform without prewarping is several percent off here (its frequency
    # warping f_a = (fs/pi) tan(pi f/fs): 7 % in |Wk| at 16 Hz, fs = 100 Hz, see
    # docs/roads_and_metrics.md); this filter is measured on its own check band
    f = filt.check_band()
    assert np.abs(np.abs(filt.frequency_response(f)) / np.abs(weighting_response(f, w)) - 1
                  ).max() == pytest.approx(filt.max_error)


@pytest.mark.parametrize("fs,f0", [(100.0, 16.0), (1000.0, 16.0), (1000.0, 4.0), (200.0, 2.0)])
def test_filter_time_domain_sine(fs, f0):
    filt = WeightingFilter(fs)
    t = np.arange(0, 60.0, 1 / fs)
    y = filt.lfilter(np.sin(2 * np.pi * f0 * t))
    amp = np.sqrt(2) * np.std(y[int(30 * fs):])
    assert amp == pytest.approx(abs(weighting_response(f0)), rel=0.01)


def test_streaming_equals_batch_and_batches_broadcast():
    filt = WeightingFilter(500.0)
    x = np.random.default_rng(0).normal(size=(3, 2000))
    y = filt.lfilter(x)
    filt.reset((3,))
    ys = np.stack([filt.step(x[:, k]) for k in range(x.shape[1])], axis=1)
    assert ys == pytest.approx(y, rel=1e-9, abs=1e-12)


def test_fft_weighting_exact_for_periodic_sine():
    fs, n = 256.0, 4096
    t = np.arange(n) / fs
    f0 = 8.0  # integer number of cycles in the record
    y = weight_fft(np.sin(2 * np.pi * f0 * t), fs)
    h = weighting_response(f0)
    assert y == pytest.approx(abs(h) * np.sin(2 * np.pi * f0 * t + np.angle(h)), abs=1e-12)


def test_vdv_mtvv_aw_closed_forms():
    fs, A, T = 1000.0, 0.8, 20.0
    t = np.arange(0, T, 1 / fs)
    x = A * np.sin(2 * np.pi * 5 * t)
    assert a_w_rms(x) == pytest.approx(A / np.sqrt(2), rel=1e-6)
    assert vdv(x, fs) == pytest.approx(A * (3 * T / 8) ** 0.25, rel=1e-4)
    assert mtvv(x, fs) == pytest.approx(A / np.sqrt(2), rel=1e-3)
    # a 1 s burst in 20 s of silence: MTVV sees it, a_w is diluted
    burst = np.where((t > 5) & (t <= 6), x, 0.0)
    assert mtvv(burst, fs) == pytest.approx(A / np.sqrt(2), rel=1e-2)
    assert a_w_rms(burst) == pytest.approx(A / np.sqrt(2) / np.sqrt(T), rel=1e-2)
    r = running_rms(burst, fs)
    assert r.shape == burst.shape and r[:4000].max() == 0.0


def test_comfort_labels_overlap_as_in_annex_c():
    assert comfort_label(0.2) == ("not uncomfortable",)
    assert comfort_label(0.55) == ("a little uncomfortable", "fairly uncomfortable")
    assert comfort_label(0.9) == ("fairly uncomfortable", "uncomfortable")
    assert comfort_label(2.2) == ("very uncomfortable", "extremely uncomfortable")
    assert comfort_label(5.0) == ("extremely uncomfortable",)
    for bad in (-0.1, float("nan")):
        with pytest.raises(ValueError, match="a_w must be"):
            comfort_label(bad)


def test_filter_arguments():
    with pytest.raises(ValueError, match="positive sample rate"):
        WeightingFilter(0.0)
    with pytest.raises(ValueError, match="equalizer_order"):
        WeightingFilter(100.0, equalizer_order=-1)
