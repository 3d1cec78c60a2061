"""Friction model extraction of Sec. 3.7 / 4.3.6 (Eq. 4.3, 4.4, Figs. 4.14-4.18).

Synthetic but realistic joint-6 records (no simulation of the arm: fast):

* ``qdot``: eight raised-cosine moves (6-10 s, peaks 0.10-0.30 rad/s, both
  directions) separated by 1-2 s rests, plus 0.5 mrad/s measurement noise;
* ``tau_motor``: a gravity-like sinusoid of the joint angle plus a slow drift
  and 20 N m noise: -1100 ... 3100 N m;
* true friction: the magnitude of Eq. 4.3 with the "reading" sigmas of joint
  6 (Table C.2 as read by ``parameters.py``): 360 ... 1500 N m;
* ``a_hat``: the true magnitude through a first-order lag of time constant
  ``lag`` (the estimator's convergence) whose rate is gated by speed,
  ``min(1, |qdot| / 0.02) / lag`` (like the Friedland-Park rate
  ``k mu |qdot|``, which vanishes at rest: the estimate freezes), starting at
  0, times a learning curve ``1 - exp(-moving time / 0.4 s)``, plus a decaying
  oscillating overshoot and 10 N m of white noise.
"""


import numpy as np
import pytest

from shipcrane_drake.analysis import friction_extraction as fx
from shipcrane_drake.analysis import friction_fit
from shipcrane_drake.model.friction import torque_dependent_magnitude
from shipcrane_drake.viz.plots import friction_extraction_plots as fplots
from shipcrane_drake.model.arm import DEFAULT_ARM, load_arm

ARM = load_arm(DEFAULT_ARM)  # the thesis's arm (data/arms/garretson-2005.yaml)

SIGMA_J6 = np.array(
    [s[2] for s in ARM.friction.torque_dependent.sigma_set("reading").as_arrays()]
)
RATE_HZ = 200.0
GATE_SPEED = 0.02  # rad/s: speed above which the synthetic estimator runs at full rate
MOVES = (  # (rest before, duration, peak speed)
    (1.0, 8.0, 0.20),
    (1.5, 10.0, -0.25),
    (1.0, 6.0, 0.12),
    (2.0, 10.0, -0.30),
    (1.0, 8.0, 0.30),
    (1.5, 8.0, -0.15),
    (1.0, 6.0, 0.22),
    (1.0, 6.0, -0.10),
)


def speed_profile(moves=MOVES, rate=RATE_HZ, final_rest=1.0):
    h = 1.0 / rate
    segments = []
    for rest, duration, peak in moves:
        segments.append(np.zeros(int(round(rest * rate))))
        s = np.arange(int(round(duration * rate))) * h
        segments.append(0.5 * peak * (1.0 - np.cos(2.0 * np.pi * s / duration)))
    segments.append(np.zeros(int(round(final_rest * rate))))
    v = np.concatenate(segments)
    return np.arange(v.size) * h, v


def synthetic_record(lag=0.1, seed=20050408, moves=MOVES, noise=10.0, qdot_profile=None):
    """``(t, qdot, tau_motor, a_hat, true_friction, rate)`` of a joint-6-like record."""
    rng = np.random.default_rng(seed)
    if qdot_profile is None:
        t, v = speed_profile(moves)
    else:
        t, v = qdot_profile
    h = t[1] - t[0]
    q = np.cumsum(v) * h
    qdot = v + rng.normal(0.0, 5e-4, v.size)
    tau = (
        1500.0 * np.sin(3.0 * q + 0.7)
        + 600.0 * np.sin(2.0 * np.pi * 0.05 * t)
        + 1000.0
        + rng.normal(0.0, 20.0, v.size)
    )
    true = torque_dependent_magnitude(qdot, tau, *SIGMA_J6)
    rate = np.minimum(1.0, np.abs(qdot) / GATE_SPEED) / lag
    lagged = np.zeros_like(true)  # the estimator starts from z = 0
    gain = 1.0 - np.exp(-rate * h)
    for k in range(1, true.size):
        lagged[k] = lagged[k - 1] + gain[k] * (true[k] - lagged[k - 1])
    moving_time = np.cumsum(np.abs(qdot) > 0.01) * h
    learning = 1.0 - np.exp(-moving_time / 0.4)
    overshoot = 0.3 * true * np.exp(-moving_time / 0.4) * np.sin(2.0 * np.pi * moving_time)
    a_hat = lagged * learning + overshoot + rng.normal(0.0, noise, v.size)
    return t, qdot, tau, a_hat, true, rate


@pytest.fixture(scope="module")
def record():
    return synthetic_record(lag=0.1)


@pytest.fixture(scope="module")
def extraction(record):
    t, qdot, tau, a_hat, true, _ = record
    return fx.extract_friction_model(t, qdot, tau, a_hat, true)


def test_record_is_joint_6_like(record):
    t, qdot, tau, a_hat, true, _ = record
    assert 0.28 < np.max(np.abs(qdot)) < 0.32
    assert tau.min() < 0 < 2000 < tau.max() < 4000
    assert 340 < true.min() and true.max() < 1600
    assert a_hat[0] == pytest.approx(0.0, abs=50.0)  # learning starts from nothing


def test_recovers_sigmas_and_eq_4_4_error_below_1_percent(extraction, record):
    t, qdot, tau, a_hat, true, _ = record
    r = extraction
    assert r.status > 0
    assert r.initial_guess_rule == "grid-nnls"
    # Table 4.8: 0.44 %; project target < 1 %.
    assert r.mean_percent_error < 1.0
    assert r.std_percent_error < 1.0
    assert r.mean_percent_error_kept < 1.0
    assert np.all(np.isfinite(r.error_percent[r.evaluation_mask]))
    assert np.array_equal(r.evaluation_mask, r.moving & np.isfinite(r.error_percent))
    # The velocity factor and the level are recovered; sigma3 / sigma4 only
    # jointly (|tau| and tau^2 correlate over the recorded torques).
    assert r.fitted_sigma[0] == pytest.approx(SIGMA_J6[0], rel=0.03)
    assert r.fitted_sigma[1] == pytest.approx(SIGMA_J6[1], rel=0.03)
    tau_k = tau[r.kept]
    poly_fit = torque_dependent_magnitude(0.0, tau_k, *r.fitted_sigma)
    poly_true = torque_dependent_magnitude(0.0, tau_k, *SIGMA_J6)
    assert np.max(np.abs(poly_fit / poly_true - 1.0)) < 0.03
    assert abs(r.sigma_correlation[2, 3]) > 0.8
    assert 1.0 < r.jacobian_condition < 1e4
    assert np.all(np.isfinite(r.sigma_std_error))
    assert r.residual_rms < 0.05 * np.median(true)
    np.testing.assert_allclose(r.predict(qdot, tau), r.predicted_friction)


def test_kept_mask_excludes_near_zero_velocity_and_learning_transient(extraction, record):
    t, qdot, tau, a_hat, true, _ = record
    r = extraction
    assert r.min_speed == fx.DEFAULT_MIN_SPEED
    assert r.learning_time_s == fx.DEFAULT_LEARNING_TIME_S
    # Kept samples move, and come after the learning transient.
    assert np.all(np.abs(qdot[r.kept]) >= r.min_speed)
    assert np.all(t[r.kept] >= r.learning_end)
    # There was something to remove of both kinds.
    first_motion = t[np.argmax(np.abs(qdot) >= r.min_speed)]
    assert r.learning_end >= first_motion + r.learning_time_s
    assert np.any((t >= r.learning_end) & (np.abs(qdot) < r.min_speed))
    assert np.any((t < r.learning_end) & (np.abs(qdot) >= r.min_speed))
    assert not np.any(r.kept[(t < r.learning_end) | (np.abs(qdot) < r.min_speed)])
    # The moving time before learning_end is the learning time (one sample).
    h = t[1] - t[0]
    moving_before = np.sum(r.moving & (t < r.learning_end)) * h
    assert moving_before == pytest.approx(r.learning_time_s, abs=1.5 * h)
    assert r.n_kept == r.kept.sum() and r.n_moving == r.moving.sum()


def test_removing_the_learning_transient_matters(record, extraction):
    t, qdot, tau, a_hat, true, _ = record
    with_transient = fx.extract_friction_model(t, qdot, tau, a_hat, true, learning_time_s=0.0)
    assert with_transient.learning_end == t[0]
    assert with_transient.mean_percent_error > 2.0 * extraction.mean_percent_error
    # An explicit absolute end time overrides the rule.
    explicit = fx.extract_friction_model(
        t, qdot, tau, a_hat, true, learning_end=extraction.learning_end
    )
    assert np.array_equal(explicit.kept, extraction.kept)
    assert explicit.learning_time_s is None


@pytest.mark.parametrize(
    "factor", [(5.0, 0.2, 10.0, 0.1), (0.1, 3.0, 0.1, 8.0)], ids=["high-low", "low-high"]
)
def test_fit_does_not_depend_on_the_initial_guess(record, extraction, factor):
    t, qdot, tau, a_hat, true, _ = record
    guess = SIGMA_J6 * np.array(factor)  # off by 3-10 times per parameter
    r = fx.extract_friction_model(t, qdot, tau, a_hat, true, initial_guess=guess)
    assert r.initial_guess_rule == "user"
    np.testing.assert_array_equal(r.initial_guess, guess)
    assert r.status > 0
    assert r.mean_percent_error < 1.0
    # Same minimum as from the data-driven guess.
    np.testing.assert_allclose(
        r.predicted_friction[r.kept], extraction.predicted_friction[r.kept], rtol=1e-5
    )
    assert r.cost == pytest.approx(extraction.cost, rel=1e-6)


def test_data_driven_initial_guess_is_not_the_truth_but_close(extraction):
    guess = extraction.initial_guess
    assert not np.allclose(guess, SIGMA_J6, rtol=1e-3)
    assert guess[0] == pytest.approx(SIGMA_J6[0], rel=0.5)
    assert guess[1] == pytest.approx(SIGMA_J6[1], rel=0.5)


def test_lag_bias_and_its_correction_with_the_known_estimator_rate():
    t, qdot, tau, a_hat, true, rate = synthetic_record(lag=0.5)
    plain = fx.extract_friction_model(t, qdot, tau, a_hat, true)
    corrected = fx.extract_friction_model(t, qdot, tau, a_hat, true, estimator_rate=rate)
    # A 0.5 s lag against 6-10 s moves biases the plain fit beyond the target...
    assert plain.mean_percent_error > 1.0
    assert plain.fitted_sigma[0] < SIGMA_J6[0]
    # ... the lag correction (Eq. 3.22 inverted) removes it.
    assert corrected.lag_corrected and not plain.lag_corrected
    assert corrected.mean_percent_error < 0.3
    assert corrected.fitted_sigma[0] == pytest.approx(SIGMA_J6[0], rel=0.02)
    assert corrected.fitted_sigma[1] == pytest.approx(SIGMA_J6[1], rel=0.02)


def test_friedland_park_rate_and_lag_correction_helpers():
    qdot = np.array([-0.2, 0.0, 0.1])
    np.testing.assert_allclose(fx.friedland_park_rate(qdot, 400.0, 2.0), [160.0, 0.0, 80.0])
    t = np.linspace(0.0, 1.0, 101)
    a = 500.0 * (1.0 - np.exp(-t / 0.2))  # lag 0.2 s of a step to 500
    out = fx.lag_corrected(t, a, np.where(t > 0.5, 5.0, 0.0))
    assert np.all(np.isnan(out[t <= 0.5]))
    np.testing.assert_allclose(out[(t > 0.5) & (t < 1.0)], 500.0, rtol=2e-3)


@pytest.mark.parametrize("kind", ["median", "none"])
def test_other_filters(record, kind):
    t, qdot, tau, a_hat, true, _ = record
    r = fx.extract_friction_model(t, qdot, tau, a_hat, true, filter_kind=kind)
    assert r.mean_percent_error < 1.0
    assert r.filter_kind == kind and r.cutoff_hz is None
    if kind == "none":
        np.testing.assert_array_equal(r.filtered_estimate, a_hat)


def test_butterworth_filter_is_zero_phase_and_smooths(record, extraction):
    t, qdot, tau, a_hat, true, _ = record
    r = extraction
    assert (r.filter_kind, r.cutoff_hz, r.filter_order) == ("butter", 2.0, 2)
    kept = r.kept
    # The 10 N m white noise is what the filter takes out ...
    assert np.std((a_hat - r.filtered_estimate)[kept]) == pytest.approx(10.0, rel=0.2)
    # ... leaving a smooth estimate (second differences 100 times smaller).
    triple = kept[2:] & kept[1:-1] & kept[:-2]
    curvature_filtered = np.diff(r.filtered_estimate, 2)[triple]
    assert np.std(curvature_filtered) < 0.01 * np.std(np.diff(a_hat, 2)[triple])
    # Zero phase: a slow sinusoid comes out without delay.
    s = np.sin(2 * np.pi * 0.1 * t)
    out = fx.filter_estimates(t, s, "butter", 2.0, 2)
    np.testing.assert_allclose(out[200:-200], s[200:-200], atol=1e-3)


def test_non_uniform_sampling_is_refused_by_the_filters(record):
    t, qdot, tau, a_hat, true, _ = record
    jittered = t + np.where(np.arange(t.size) % 2 == 1, 0.2 * (t[1] - t[0]), 0.0)
    with pytest.raises(ValueError, match="uniform sample time"):
        fx.extract_friction_model(jittered, qdot, tau, a_hat, true)
    r = fx.extract_friction_model(jittered, qdot, tau, a_hat, true, filter_kind="none")
    assert r.mean_percent_error < 1.0


def test_too_few_moving_samples_raise_with_the_count():
    t, v = speed_profile(moves=((5.0, 4.0, 0.2),), final_rest=5.0)
    t, qdot, tau, a_hat, true, _ = synthetic_record(qdot_profile=(t, v))
    # 4 s of motion, 3 s of it learning: fine with the default minimum...
    ok = fx.extract_friction_model(t, qdot, tau, a_hat, true)
    assert ok.n_kept >= fx.DEFAULT_MIN_SAMPLES
    # ... but not when more are asked for, or the learning time eats it all.
    with pytest.raises(ValueError, match=r"need at least 100000 kept samples .*found \d+ "):
        fx.extract_friction_model(t, qdot, tau, a_hat, true, min_samples=100000)
    with pytest.raises(fx.TooFewSamples, match=r"too few samples.*found 0 \(of \d+ samples, \d+ moving\)"):
        fx.extract_friction_model(t, qdot, tau, a_hat, true, learning_time_s=10.0)
    rest = np.zeros_like(qdot)
    with pytest.raises(ValueError, match=r"found 0 \(of \d+ samples, 0 moving\)"):
        fx.extract_friction_model(t, rest, tau, a_hat, true)


def test_constant_speed_cannot_separate_sigma1_and_warns():
    t = np.arange(0.0, 30.0, 1.0 / RATE_HZ)
    v = np.full(t.size, 0.15)
    t, qdot, tau, a_hat, true, _ = synthetic_record(qdot_profile=(t, v))
    qdot = np.full(t.size, 0.15)  # exactly constant measured speed
    true = torque_dependent_magnitude(qdot, tau, *SIGMA_J6)
    with pytest.warns(RuntimeWarning, match="ill-conditioned"):
        r = fx.extract_friction_model(t, qdot, tau, a_hat, true)
    assert r.jacobian_condition > friction_fit.ILL_CONDITIONED
    # It still reproduces the friction at the recorded speed ...
    assert r.mean_percent_error < 1.0
    # ... but not at another speed, unless sigma1 happened to come out right.
    other = r.predict(0.3, tau[r.kept])
    true_other = torque_dependent_magnitude(0.3, tau[r.kept], *SIGMA_J6)
    sigma1_right = abs(r.fitted_sigma[0] / SIGMA_J6[0] - 1.0) < 0.01
    assert sigma1_right or np.mean(np.abs(other / true_other - 1.0)) > 0.01


def test_without_true_friction(record):
    t, qdot, tau, a_hat, _, _ = record
    r = fx.extract_friction_model(t, qdot, tau, a_hat)
    assert r.error_percent is None and r.mean_percent_error is None
    assert r.fitted_sigma[0] == pytest.approx(SIGMA_J6[0], rel=0.03)


def test_percent_error_is_eq_4_4_and_undefined_at_zero():
    out = friction_fit.percent_error([110.0, 5.0, 90.0], [100.0, 0.0, -100.0])
    np.testing.assert_allclose(out[[0, 2]], [10.0, 10.0])
    assert np.isnan(out[1])


def test_argument_checks(record):
    t, qdot, tau, a_hat, true, _ = record
    with pytest.raises(ValueError, match="same length"):
        fx.extract_friction_model(t, qdot[:-1], tau, a_hat, true)
    with pytest.raises(ValueError, match="filter_kind"):
        fx.extract_friction_model(t, qdot, tau, a_hat, true, filter_kind="kalman")
    with pytest.raises(ValueError, match="cutoff_hz"):
        fx.extract_friction_model(t, qdot, tau, a_hat, true, cutoff_hz=500.0)
    with pytest.raises(ValueError, match="initial_guess"):
        fx.extract_friction_model(t, qdot, tau, a_hat, true, initial_guess=[1.0, 2.0])


def test_figures_4_14_to_4_18_are_written(tmp_path, extraction, record):
    t, qdot, tau, a_hat, true, _ = record
    paths = fplots.save_friction_extraction_figures(
        extraction, t, qdot, tau, a_hat, true, out_dir=tmp_path, dpi=60
    )
    assert [p.name for p in paths] == [
        "fig_4_14_true_friction.png",
        "fig_4_15_raw_estimates.png",
        "fig_4_16_filtered_estimates.png",
        "fig_4_17_curve_fit.png",
        "fig_4_18_predicted_profile.png",
    ]
    for p in paths:
        assert p.is_file() and p.stat().st_size > 5000
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # Each plot function returns a Figure on its own; Fig. 4.14 needs the truth.
    fig = fplots.plot_curve_fit(extraction, t, qdot, tau, a_hat)
    assert len(fig.axes) == 3
    with pytest.raises(ValueError, match="true_friction"):
        fplots.plot_true_friction(extraction, t, qdot, tau, a_hat, None)
    without = fplots.save_friction_extraction_figures(
        extraction, t, qdot, tau, a_hat, None, out_dir=tmp_path / "no_truth", dpi=40
    )
    assert [p.name for p in without] == list(fplots.FIGURE_FILES[1:])
