"""Figures a person reads: a 0/1 sweep metric as bars of counts, the 3D path's
error made visible, and the Fig. 4.17 slices of the friction fit drawn where
the record has data (Sec. 4.3.6).

Everything here is synthetic (a hand-built sweep table, a helix path, an
exact Eq. 4.3 record): no simulation, a few seconds in all.
"""

import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import PathCollection, PolyCollection
from matplotlib.container import BarContainer
from matplotlib.patches import Polygon, Rectangle

from shipcrane_drake.analysis.friction_extraction import extract_friction_model
from shipcrane_drake.sweeps.statistics import MetricSummary, SweepAnalysis, target_probability
from shipcrane_drake.viz.plots import friction_extraction_plots as fplots
from shipcrane_drake.viz.plots import sweep as sweep_plots
from shipcrane_drake.viz.plots.run_figures import (
    MAX_PATH_POINTS,
    error_magnification,
    figure_path_3d,
    path_error,
    path_samples,
)
from shipcrane_drake.viz.plots.run_view import RunView


# --------------------------------------------------------------------------
# 1. A 0/1 sweep metric: bars of counts, not a histogram
# --------------------------------------------------------------------------
@pytest.mark.parametrize("values, levels", [
    ([0, 1, 1, 0, 1], [0.0, 1.0]),
    ([1.0, 1.0, np.nan, 1.0], [0.0, 1.0]),  # every point holds: the 0 misses still get a bar
    ([True, False, True], [0.0, 1.0]),
    ([3, 1, 2, 2, 3], [1.0, 2.0, 3.0]),
    ([0.0, 0.5, 1.0], None),  # not integers
    (list(range(sweep_plots.MAX_LEVELS + 1)), None),  # too many values
    ([np.nan, np.nan], None),
])
def test_discrete_levels(values, levels):
    assert sweep_plots.discrete_levels(values) == levels


def test_distribution_kind_picks_bars_for_few_values_only():
    rng = np.random.default_rng(3)
    assert sweep_plots.distribution_kind(rng.integers(0, 2, 50)) == "bars"
    assert sweep_plots.distribution_kind(rng.normal(0.02, 0.005, 50)) == "histogram"
    assert sweep_plots.distribution_kind([np.nan], boolean=True) == "bars"  # a target is always bars


def _summary(metric, values):
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    p5, p50, p95 = np.percentile(v, [5, 50, 95])
    return MetricSummary(metric, v.size, v.mean(), v.std(ddof=1), v.min(), p5, p50, p95, v.max())


@pytest.fixture
def analysis():
    """Two run labels: "light" judged by the target (7 hold, 2 miss, 1 stopped without a value),
    "heavy" not judged by it (no value); a continuous peak error on both."""
    rng = np.random.default_rng(7)
    rows = []
    light = [1, 1, 1, 0, 1, 1, 0, 1, 1, np.nan]
    for k, value in enumerate(light):
        rows.append({"point": k, "run": "light", "status": "stopped" if np.isnan(value) else "ok",
                     "m:light_all.meets_target": value, "m:peak_m": rng.uniform(0.01, 0.03),
                     "m:stops": k % 3})
    for k in range(6):
        rows.append({"point": k, "run": "heavy", "status": "ok", "m:light_all.meets_target": np.nan,
                     "m:peak_m": rng.uniform(0.02, 0.04), "m:stops": min(k, 1)})
    table = pd.DataFrame(rows)
    metrics, target = ["light_all.meets_target", "peak_m", "stops"], "light_all.meets_target"
    runs = ["light", "heavy"]
    distributions = {run: {m: _summary(m, table[table.run == run][f"m:{m}"]) if m == "peak_m" else None
                           for m in metrics} for run in runs}
    probabilities = {run: {target: target_probability(target, table[table.run == run][f"m:{target}"],
                                                      table[table.run == run]["status"])} for run in runs}
    return SweepAnalysis(directory=None, manifest={}, results=table, results_file="results.csv", run_labels=runs,
                         metrics=metrics, targets=[target], status_counts={}, throughput=None,
                         distributions=distributions, target_probabilities=probabilities, regressions={},
                         indices={}, failed=table.iloc[:0])


def _bars(fig):
    return [c for ax in fig.axes for c in ax.containers if isinstance(c, BarContainer)]


def test_a_target_is_drawn_as_labelled_bars_of_counts(analysis):
    fig = sweep_plots.figure_distribution(analysis, "light_all.meets_target")
    axes = fig.axes[0]
    bars = _bars(fig)
    # one bar per value of the judged run label ("heavy" is not judged by the target: left out)
    assert [c.get_label() for c in bars] == ["holds", "misses"]
    assert [patch.get_width() for c in bars for patch in c] == [7, 3]  # the stopped point is a miss
    assert [t.get_text() for t in axes.get_yticklabels()] == ["light"]
    # no histogram: only the bars' rectangles, no step polygon
    assert not [p for p in axes.patches if isinstance(p, Polygon)]
    assert all(isinstance(p, Rectangle) for p in axes.patches) and len(axes.patches) == 2
    texts = " ".join(t.get_text() for t in axes.texts)
    assert "holds 7 (70.0 %)" in texts and "misses 3 (30.0 %, 1 stopped)" in texts


def test_a_few_valued_integer_metric_is_drawn_as_bars_of_each_value(analysis):
    fig = sweep_plots.figure_distribution(analysis, "stops")
    bars = _bars(fig)
    assert [c.get_label() for c in bars[:3]] == ["0", "1", "2"]
    table = analysis.results
    expected = [int(np.sum((table.run == run) & (table["m:stops"] == level)))
                for run in ("light", "heavy") for level in (0, 1, 2)]
    assert expected == [4, 3, 3, 1, 5, 0]  # the stopped point has its value too
    assert [patch.get_width() for c in bars for patch in c] == expected
    assert "0 4 (40.0 %) | 1 3 (30.0 %) | 2 3 (30.0 %)" in " ".join(t.get_text() for t in fig.axes[0].texts)


def test_a_continuous_metric_stays_a_histogram(analysis):
    fig = sweep_plots.figure_distribution(analysis, "peak_m")
    axes = fig.axes[0]
    assert not _bars(fig)
    assert [p for p in axes.patches if isinstance(p, Polygon)]  # histtype "stepfilled"/"step"


def test_save_sweep_figures_writes_the_bars_under_the_histogram_name(analysis, tmp_path):
    written = sweep_plots.save_sweep_figures(analysis, tmp_path)
    assert written["light_all.meets_target"]["hist"].name == "hist_light_all.meets_target.png"
    assert written["light_all.meets_target"]["hist"].stat().st_size > 0


def test_save_sweep_figures_draws_only_the_metrics_asked_for_and_names_an_unknown_one(analysis, tmp_path):
    written = sweep_plots.save_sweep_figures(analysis, tmp_path, metrics=["peak_m"])
    assert list(written) == ["peak_m"]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in written["peak_m"].values())
    with pytest.raises(ValueError, match=r"metrics: \['peak_cm'\] not recorded by this sweep"):
        sweep_plots.save_sweep_figures(analysis, tmp_path / "other", metrics=["peak_m", "peak_cm"])
    assert not (tmp_path / "other").exists()


# --------------------------------------------------------------------------
# 2. The 3D path shows its error
# --------------------------------------------------------------------------
def _helix_view(n=600, error_cm=(0.0, 2.0)):
    t = np.linspace(0.0, 30.0, n)
    commanded = np.column_stack([1.5 + 0.5 * np.cos(0.2 * t), 0.5 * np.sin(0.2 * t), 0.3 + 0.02 * t])
    direction = np.column_stack([np.cos(t), np.sin(t), np.zeros_like(t)])
    size = 0.01 * np.interp(t, [0.0, 30.0], error_cm) * (1.0 + 0.5 * np.sin(0.7 * t))
    actual = commanded + size[:, None] * direction
    state = np.zeros((n, 12))
    state[:, :3] = actual  # the view's forward kinematics below reads the first three "joints" as x, y, z
    x_ref = np.zeros((n, 12))
    x_ref[:, :3] = commanded
    error = np.linalg.norm(actual - commanded, axis=1)
    metrics = {"scenario": "light-payload", "variant": "compensated",
               "segments": [{"name": "A-B", "start_s": 0.0, "end_s": 15.0},
                            {"name": "B-C", "start_s": 15.0, "end_s": 30.0}]}
    view = RunView(metrics, {"joint_state": (t, state), "x_reference": (t, x_ref)},
                   {"t": t, "translational_m": error}, lambda q: np.asarray(q)[:, :3])
    return view, commanded, actual, error


def _coloured(fig):
    return [c for ax in fig.axes for c in ax.collections
            if isinstance(c, PathCollection) and c.get_array() is not None]


def test_path_colour_is_the_translational_error_in_cm():
    view, commanded, actual, error = _helix_view()
    fig = figure_path_3d(view)
    (points,) = _coloured(fig)
    np.testing.assert_array_equal(points.get_array(), 100.0 * error)  # n < MAX_PATH_POINTS: every sample
    colorbar_axes = [ax for ax in fig.axes if ax.get_ylabel() == "translational error (cm)"]
    assert len(colorbar_axes) == 1


def test_path_error_is_the_runs_series_even_on_another_time_base():
    view, _, _, error = _helix_view()
    t = view.errors["t"]
    view.errors = {"t": t[::2], "translational_m": error[::2]}
    _, _, _, on_path = path_error(view)
    np.testing.assert_allclose(on_path[::2], error[::2], rtol=0, atol=0)
    # between the series' samples: linear interpolation on the uniform time base, the midpoint
    np.testing.assert_allclose(on_path[1:-1:2], 0.5 * (error[:-2:2] + error[2::2]), rtol=1e-12)


def test_the_error_is_drawn_magnified_by_the_stated_factor():
    view, commanded, actual, error = _helix_view()
    extent = float(np.ptp(commanded, axis=0).max())
    factor = error_magnification(extent, float(error.max()))
    # the largest 1-2-5 step that keeps the magnified peak within a quarter of the extent
    assert factor * error.max() <= 0.25 * extent
    larger = {1: 2, 2: 5, 5: 10}[int(round(factor / 10 ** np.floor(np.log10(factor))))] * 10 ** np.floor(
        np.log10(factor))
    assert larger * error.max() > 0.25 * extent
    fig = figure_path_3d(view)
    axes = fig.axes[0]
    lines = axes.get_lines()
    assert [line.get_label() for line in lines][0] == "commanded"
    np.testing.assert_allclose(np.column_stack(lines[0].get_data_3d()), commanded)  # the commanded path kept
    shown = np.column_stack(lines[1].get_data_3d())
    np.testing.assert_allclose(shown, commanded + factor * (actual - commanded), atol=1e-12)
    assert f"x {factor:g}" in fig.get_suptitle()
    assert any(f"error x {factor:g}" in t.get_text() for t in fig.legends[0].get_texts())


def test_error_magnification_edges():
    assert error_magnification(2.0, 0.0) == 1.0  # nothing to magnify
    assert error_magnification(2.0, 1.0) == 1.0  # already visible
    assert error_magnification(3.0, 0.02) == 20.0  # 37.5 wanted: 20, not 50
    assert error_magnification(1.0, 0.0025) == 100.0


def test_a_long_path_is_drawn_at_a_stride_with_its_peak():
    n, peak = 3 * MAX_PATH_POINTS + 7, 12_345
    index = path_samples(n, peak)
    assert peak in index and n - 1 in index and index[0] == 0
    assert len(index) <= MAX_PATH_POINTS + 2 and np.all(np.diff(index) > 0)


# --------------------------------------------------------------------------
# 3. Fig. 4.17: the fit's slices where the record has data
# --------------------------------------------------------------------------
SIGMA = np.array([10.0, 350.0, 0.0166, 1.12e-5])  # joint 6's reading of Table C.2


def _by_hand(speed, tau):
    return (1.0 + SIGMA[0] * np.abs(speed)) * (SIGMA[1] + SIGMA[2] * np.abs(tau) + SIGMA[3] * tau * tau)


@pytest.fixture(scope="module")
def two_speed_record():
    """Like the light task's joint 6: slow (0.07 rad/s) only while tau_motor < 0, fast (0.17 rad/s)
    wherever tau_motor > 0; the estimate is Eq. 4.3 itself, so the fit is exact."""
    rate = 100.0
    slow, fast = 900, 2100
    t = np.arange(slow + fast) / rate
    qdot = np.concatenate([0.07 + 0.004 * np.sin(np.linspace(0, 20, slow)),
                           0.17 + 0.003 * np.sin(np.linspace(0, 30, fast))])
    tau = np.concatenate([np.linspace(-400.0, -20.0, slow), np.linspace(0.0, 1800.0, fast)])
    a_hat = _by_hand(qdot, tau)
    result = extract_friction_model(t, qdot, tau, a_hat, a_hat, filter_kind="none", learning_time_s=0.0)
    return result, t, qdot, tau, a_hat


def test_the_fit_is_exact_on_the_synthetic_record(two_speed_record):
    result = two_speed_record[0]
    np.testing.assert_allclose(result.fitted_sigma, SIGMA, rtol=1e-5)


def test_slices_lie_on_the_samples_they_are_drawn_over(two_speed_record):
    result, t, qdot, tau, a_hat = two_speed_record
    kept = result.kept
    speed_k, tau_k, y_k = np.abs(qdot[kept]), tau[kept], result.fit_target[kept]
    curves = fplots.slice_curves(result, qdot, tau)
    slow_level = curves["tau"][0][0]
    assert slow_level == pytest.approx(np.percentile(speed_k, 10))
    for level, x, f in curves["tau"]:
        drawn = np.isfinite(f)
        assert drawn.any()
        # the slice's values are Eq. 4.3 at (level, tau), computed by hand
        np.testing.assert_allclose(f[drawn], _by_hand(level, x[drawn]), rtol=1e-5)
        band = np.abs(speed_k - level) <= fplots.SLICE_BAND * np.ptp(speed_k)
        gap = fplots.SLICE_GAP * np.ptp(tau_k)
        # drawn only near a kept sample at that speed ...
        assert all(np.min(np.abs(tau_k[band] - x_i)) <= gap for x_i in x[drawn])
        # ... and there it lies on the data, within the spread of the speed band:
        # (1 + s1 v) / (1 + s1 level) - 1 for |v - level| <= the band's half width
        half = fplots.SLICE_BAND * np.ptp(speed_k)
        spread = SIGMA[0] * half / (1.0 + SIGMA[0] * (level - half))
        on_curve = np.interp(tau_k[band], x[drawn], f[drawn])
        assert np.max(np.abs(y_k[band] / on_curve - 1.0)) <= spread + 1e-3
    # the slow slice is drawn only over the torques the slow samples had (-400..-20 N m, + the gap) ...
    level, x, f = curves["tau"][0]
    assert np.nanmax(np.where(np.isfinite(f), x, np.nan)) <= -20.0 + fplots.SLICE_GAP * np.ptp(tau_k)
    # ... where a slice over the whole axis lies ~38 % (about 400 N m) below the fast samples
    fast = speed_k > 0.15
    full_range = _by_hand(level, tau_k[fast])
    assert np.median(y_k[fast] - full_range) > 300.0


def test_figure_4_17_draws_the_fit_at_each_kept_sample_and_the_backed_slices(two_speed_record):
    result, t, qdot, tau, a_hat = two_speed_record
    fig = fplots.plot_curve_fit(result, t, qdot, tau, a_hat)
    speed_panel, torque_panel = fig.axes[0], fig.axes[1]
    per_sample = [c for c in torque_panel.collections if c.get_label().startswith("curve fit at")]
    assert len(per_sample) == 1
    x, y = per_sample[0].get_offsets().T
    kept = np.nonzero(result.kept)[0][:: int(np.ceil(result.kept.sum() / fplots.MAX_POINTS))]
    np.testing.assert_allclose(x, tau[kept])
    np.testing.assert_allclose(y, _by_hand(qdot[kept], tau[kept]), rtol=1e-5)
    curves = fplots.slice_curves(result, qdot, tau)
    lines = [line for line in torque_panel.get_lines() if line.get_label().startswith("curve fit, |qdot|")]
    assert len(lines) == 3
    for line, (level, xs, f) in zip(lines, curves["tau"]):
        np.testing.assert_array_equal(line.get_ydata(), f)
        assert f"{level:.3f} rad/s" in line.get_label()
    assert len([line for line in speed_panel.get_lines() if line.get_label().startswith("curve fit, tau")]) == 3
    assert not [c for c in torque_panel.collections if isinstance(c, PolyCollection)]
