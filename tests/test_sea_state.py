"""Irregular seas (issue 16): the spectra, their realisations, the checks, a short run.

The statistics are of long realisations of the motion FUNCTION (no
simulation): fast.
"""

import dataclasses
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.signal import welch

from shipcrane_drake.model import sea_spectra
from shipcrane_drake.model.parameters import DATA_DIR
from shipcrane_drake.model.sea_state import MotionSpectra, SeaStateSpec, WaveSpectrum, sea_state_components, target_spectrum
from shipcrane_drake.model.ship_frames import (
    ShipMotionSpec,
    deck_accelerations,
    deck_positions,
    deck_velocities,
    thesis_ship_motion,
)

EXAMPLE = DATA_DIR / "examples" / "light-payload-sea-state-4.yaml"
FS_HZ = 2.0


def _realisation(components, joint, periods=16):
    """Joint ``joint``'s positions over ``periods`` repeat periods of the grid, at FS_HZ."""
    w = components.frequency[joint]
    dw = w[1] - w[0]
    t = np.arange(0.0, periods * 2 * math.pi / dw, 1.0 / FS_HZ)
    return t, components.evaluate(t)[joint]


def _target_bands(w_fine, s_fine, edges_quantiles):
    cumulative = np.concatenate([[0], np.cumsum(0.5 * (s_fine[1:] + s_fine[:-1]) * np.diff(w_fine))])
    cumulative /= cumulative[-1]
    return np.interp(edges_quantiles, cumulative, w_fine)


def _band_energy(w, s, lo, hi):
    inside = (w >= lo) & (w < hi)
    return float(np.sum(s[inside]) * (w[1] - w[0]))


CASES = {
    # (a) roll of Table 4.6 as a spectrum; (b) heave of sea state 5 through the generic RAOs
    "a_roll": (SeaStateSpec(seed=3), 4),
    "b_heave": (SeaStateSpec(source="wave_spectrum", seed=5, wave=WaveSpectrum(sea_state_code=5, heading_deg=150)), 2),
}


def _target_spectrum(spec, joint, w):
    return target_spectrum(spec, joint, w)


@pytest.mark.parametrize("case", sorted(CASES))
def test_spectrum_of_a_long_realisation_matches_the_target_in_every_bulk_band(case):
    spec, joint = CASES[case]
    components = sea_state_components(spec)
    t, q = _realisation(components, joint)
    f, p = welch(q, fs=FS_HZ, nperseg=8192)
    w_est, s_est = 2 * np.pi * f, p / (2 * np.pi)  # per Hz -> per rad/s
    grid = components.frequency[joint]
    w_fine = np.linspace(grid[0] - (grid[1] - grid[0]) / 2, grid[-1] + (grid[1] - grid[0]) / 2, 20001)
    s_fine = _target_spectrum(spec, joint, w_fine)
    # 6 bands of ~15 % of the energy each (90 % of m0), their edges on the grid's cell
    # boundaries: a band holds whole components (a line spectrum cannot split one)
    dw = grid[1] - grid[0]
    edges = _target_bands(w_fine, s_fine, np.linspace(0.05, 0.95, 7))
    edges = np.unique(grid[0] - dw / 2 + np.round((edges - grid[0] + dw / 2) / dw) * dw)
    assert len(edges) == 7
    for lo, hi in zip(edges[:-1], edges[1:]):
        target = float(np.trapezoid(np.where((w_fine >= lo) & (w_fine < hi), s_fine, 0), w_fine))
        estimate = _band_energy(w_est, s_est, lo, hi)
        assert estimate == pytest.approx(target, rel=0.10), (case, lo, hi)


@pytest.mark.parametrize("case", sorted(CASES))
def test_significant_amplitude_of_a_long_realisation(case):
    spec, joint = CASES[case]
    components = sea_state_components(spec)
    _, q = _realisation(components, joint, periods=2)
    measured = 2.0 * q.std()  # A_s = 2 sqrt(m0)
    w_fine = np.linspace(0.05, 6.0, 60001)
    expected = sea_spectra.significant_amplitude(sea_spectra.spectral_moment(w_fine, _target_spectrum(spec, joint, w_fine)))
    assert measured == pytest.approx(expected, rel=0.05)
    if spec.source == "motion_spectra":  # and it is the one the scenario gave: Table 4.6's 13 deg
        assert math.degrees(measured) == pytest.approx(13.0, rel=0.05)


def test_same_seed_same_motion_other_seed_other_motion():
    t = np.linspace(0, 300, 601)
    spec = ShipMotionSpec(sea_state=SeaStateSpec(seed=11))
    again = ShipMotionSpec(sea_state=SeaStateSpec(seed=11))
    other = ShipMotionSpec(sea_state=SeaStateSpec(seed=12))
    np.testing.assert_array_equal(deck_positions(spec, t), deck_positions(again, t))
    assert np.abs(deck_positions(spec, t) - deck_positions(other, t)).max() > 1e-2


def test_one_component_spectrum_is_the_thesis_sinusoid():
    """Mode (a), N = 1, no random phases, A_s = sqrt(2) A: Tables 4.6-4.7's motion to 1e-9."""
    thesis = thesis_ship_motion()
    root2 = math.sqrt(2.0)
    spectra = MotionSpectra()
    for dof in sea_spectra.DOF_NAMES:
        name = spectra.amplitude_field(dof)
        setattr(spectra, name, getattr(spectra, name) * root2)
    sea = ShipMotionSpec(sea_state=SeaStateSpec(components=1, random_phases=False, motion_spectra=spectra))
    t = np.linspace(0.0, 120.0, 1201)
    for f in (deck_positions, deck_velocities, deck_accelerations):
        a, b = f(thesis, t), f(sea, t)
        assert np.abs(a - b).max() <= 1e-9 * max(1.0, np.abs(a).max()), f.__name__


def test_the_driver_commands_the_sum_of_the_components():
    from shipcrane_drake.systems.ship_motion_driver import ShipMotionDriver

    spec = ShipMotionSpec(sea_state=SeaStateSpec(seed=2, components=50))
    h = 1e-3
    driver = ShipMotionDriver(spec, h)
    context = driver.CreateDefaultContext()
    for t in (0.0, 3.7, 41.0):
        context.SetTime(t)
        x = driver.GetOutputPort("deck_desired_state").Eval(context)
        np.testing.assert_allclose(x[:5], deck_positions(spec, t + h), atol=1e-9)
        np.testing.assert_allclose(x[5:], deck_velocities(spec, t + h), atol=1e-9)


def test_the_generic_rao_file_is_the_documented_approximation():
    table = sea_spectra.read_rao_table(sea_spectra.GENERIC_RAO_FILE)
    w = table.frequencies_rad_s
    for heading in (0, 90, 150):
        expected = sea_spectra.generic_vessel_rao(w, heading)
        np.testing.assert_allclose(np.abs(table.at(w, heading)), np.abs(expected), rtol=1e-4, atol=1e-6)
    # long waves: the ship follows the sea (heave 1 m/m; pitch = the wave slope k cos b)
    long = sea_spectra.generic_vessel_rao(np.array([0.05]), 180.0)
    assert abs(long[2, 0]) == pytest.approx(1.0, abs=0.01)
    assert abs(long[3, 0]) == pytest.approx(0.05**2 / 9.81, rel=0.02)
    # port-starboard symmetry: sway and roll change sign, heave does not
    a, b = table.at(w, 60.0), table.at(w, 300.0)
    np.testing.assert_allclose(a[[0, 2, 3]], b[[0, 2, 3]])
    np.testing.assert_allclose(a[[1, 4]], -b[[1, 4]])


def test_jonswap_is_normalised_and_pm_is_gamma_one():
    w = np.linspace(0.05, 20, 200001)
    for gamma in (1.0, 3.3, 7.0):
        m0 = sea_spectra.spectral_moment(w, sea_spectra.jonswap(w, 2.0, 9.0, gamma))
        assert 4 * math.sqrt(m0) == pytest.approx(2.0, rel=0.02)  # A_gamma: ~1 % (DNV)
        assert sea_spectra.spectral_moment(w, sea_spectra.motion_spectrum(w, 3.0, 9.0, gamma)) == pytest.approx(
            2.25, rel=1e-4)
    np.testing.assert_allclose(sea_spectra.jonswap(w, 2.0, 9.0, 1.0), sea_spectra.pierson_moskowitz(w, 2.0, 9.0))
    peak = w[np.argmax(sea_spectra.jonswap(w, 2.0, 9.0, 3.3))]
    assert peak == pytest.approx(2 * math.pi / 9.0, rel=1e-3)


def _bad_rao(tmp_path, text):
    path = tmp_path / "bad.csv"
    path.write_text(",".join(sea_spectra.RAO_COLUMNS) + "\n" + text)
    return str(path)


@pytest.mark.parametrize("overrides, field", [
    (["sea_state.seed=-1"], "sea_state.seed"),
    (["sea_state.components=0"], "sea_state.components"),
    (["sea_state.gamma=0.5"], "sea_state.gamma"),
    (["sea_state.motion_spectra.roll_peak_period_s=0"], "sea_state.motion_spectra.roll_peak_period_s"),
    (["sea_state.motion_spectra.heave_significant_amplitude_g=-0.1"],
     "sea_state.motion_spectra.heave_significant_amplitude_g"),
    (["sea_state.source=wave_spectrum", "sea_state.wave.sea_state_code=10"], "sea_state.wave.sea_state_code"),
    (["sea_state.source=wave_spectrum", "sea_state.wave.significant_height_m=-1", "sea_state.wave.peak_period_s=8"],
     "sea_state.wave.significant_height_m"),
    (["sea_state.source=wave_spectrum", "sea_state.wave.sea_state_code=4", "sea_state.wave.heading_deg=400"],
     "sea_state.wave.heading_deg"),
    (["sea_state.source=wave_spectrum", "sea_state.wave.sea_state_code=4", "sea_state.wave.rao_file=missing.csv"],
     "sea_state.wave.rao_file"),
    (["sea_state.source=tsunami"], "sea_state.source"),
])
def test_bad_sea_states_are_named(overrides, field):
    from shipcrane_drake.scenarios.checks import check_scenario_source

    report = check_scenario_source("ship-motion", ["ship_motion=sea_state"] + overrides)
    assert report.errors and any(e.startswith(field) for e in report.errors), report.errors


def test_a_malformed_rao_file_is_named_by_line(tmp_path):
    good = "0.5,0,1,0,0,0,1,0,0,0,0,0\n"
    bad = _bad_rao(tmp_path, good + "0.6,0,abc,0,0,0,1,0,0,0,0,0\n0.4,0,1,0,0,0,1,0,0,0,0,0\n")
    with pytest.raises(sea_spectra.RaoFileError) as error:
        sea_spectra.read_rao_table(bad)
    assert "line 3: surge_amplitude_m_per_m: 'abc' is not a number" in str(error.value)
    unordered = _bad_rao(tmp_path, good + "0.4,0,1,0,0,0,1,0,0,0,0,0\n")
    with pytest.raises(sea_spectra.RaoFileError, match="line 3: frequency_rad_s: 0.4 after 0.5"):
        sea_spectra.read_rao_table(unordered)


def test_the_cli_exits_2_naming_the_field():
    result = subprocess.run([sys.executable, "-m", "shipcrane_drake", "validate", "ship-motion", "--set",
                             "ship_motion=sea_state", "--set", "sea_state.components=-3"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2, result.stdout + result.stderr
    assert "sea_state.components" in result.stdout + result.stderr


def test_sinusoidal_specs_are_untouched_by_the_new_field():
    """A spec without sea_state evaluates with exactly the old arithmetic (bit-identical)."""
    spec = thesis_ship_motion()
    assert spec.sea_state is None
    same = dataclasses.replace(spec)
    t = np.linspace(0, 50, 101)
    np.testing.assert_array_equal(deck_positions(spec, t), deck_positions(same, t))


def test_the_example_scenario_runs_two_seconds():
    """The bundled example, 2 s: the base sensors read the commanded irregular tilt."""
    from shipcrane_drake.scenarios.scenario import load_scenario
    from shipcrane_drake.studies.run import run_study

    scenario = load_scenario(str(EXAMPLE))
    assert scenario.ship_motion == "sea_state" and scenario.sea_state.wave.sea_state_code == 4
    scenario.duration_s = 2.0
    run = run_study(scenario, scenario.variants[0])
    t, tilt = run.result.signal("base_tilt")
    commanded = deck_positions(run.config.ship_motion, t)[3:5].T
    assert np.abs(commanded).max() > 1e-3  # the deck moves
    np.testing.assert_allclose(tilt[t > 0.05], commanded[t > 0.05], atol=1e-5)
    assert np.all(np.isfinite(run.errors["translational_m"]))


def test_the_sea_state_figure_draws_from_a_timeseries(tmp_path):
    from shipcrane_drake.viz.plots.sea_state_plots import save_sea_state_figure

    sea = SeaStateSpec(source="wave_spectrum", seed=4, wave=WaveSpectrum(sea_state_code=4))
    t = np.arange(0.0, 60.0, 0.05)
    q = sea_state_components(sea).evaluate(t)
    series = {"base_tilt__t": t, "base_tilt": q[[3, 4]].T, "error__t": t,
              "error__translational_m": 1e-3 * np.abs(np.sin(t))}
    path = save_sea_state_figure(series, ShipMotionSpec(sea_state=sea), tmp_path, label="test")
    assert path.is_file() and path.stat().st_size > 10000


def test_an_unused_sea_state_section_leaves_the_thesis_run_bit_identical():
    from shipcrane_drake.scenarios.scenario import load_scenario
    from shipcrane_drake.studies.run import run_study

    runs = []
    for overrides in ((), ("sea_state.seed=3", "sea_state.components=20")):
        scenario = load_scenario("ship-motion", overrides)
        scenario.duration_s = 0.3
        runs.append(run_study(scenario, scenario.variants[0]).result.signals)
    assert runs[0].keys() == runs[1].keys()
    for name in runs[0]:
        for a, b in zip(runs[0][name], runs[1][name]):
            np.testing.assert_array_equal(a, b, err_msg=name)
