"""Two architectures on the same draws (sweeps/paired.py, issue 15): wins, stops and where B stops being better."""

import math
import types

import numpy as np
import pandas as pd
import pytest

from shipcrane_drake.cli.main import main
from shipcrane_drake.sweeps.paired import magnitudes, nominal_of, paired_comparison

PARAMETERS = [
    {"name": "mass_error", "distribution": "uniform", "low": -0.1, "high": 0.1},
    {"name": "friction_scale", "distribution": "uniform", "low": 0.7, "high": 1.3},
    {"name": "lag_s", "distribution": "uniform", "low": 0.02, "high": 0.05},
]
METRIC = "peak_translational_error_m"


def _analysis(n=40, stop_a=(3,), stop_b=(5, 6)):
    rng = np.random.default_rng(2)
    rows = []
    for sample in range(n):
        mass, friction, lag = rng.uniform(-0.1, 0.1), rng.uniform(0.7, 1.3), rng.uniform(0.02, 0.05)
        m = {"mass_error": abs(mass) / 0.1, "friction_scale": abs(friction - 1) / 0.3, "lag_s": lag / 0.05}
        a = 0.026  # the thesis design: insensitive to its model
        b = 0.013 + 0.004 * m["mass_error"] + 0.0 * m["friction_scale"] + 0.02 * m["lag_s"]
        p = {"p:mass_error": mass, "p:friction_scale": friction, "p:lag_s": lag}
        rows.append({"sample": sample, "run": "a", "status": "stopped" if sample in stop_a else "ok", f"m:{METRIC}": a, **p})
        rows.append({"sample": sample, "run": "b", "status": "stopped" if sample in stop_b else "targets_missed",
                     f"m:{METRIC}": b, **p})
    return types.SimpleNamespace(results=pd.DataFrame(rows), parameters=PARAMETERS, metrics=[METRIC])


def test_the_nominal_is_the_exact_model_and_magnitudes_run_from_it_to_the_worst_bound():
    assert [nominal_of(p) for p in PARAMETERS] == [0.0, 1.0, 0.0]
    values = pd.DataFrame({"mass_error": [-0.1, 0.05], "friction_scale": [1.3, 0.85], "lag_s": [0.05, 0.02]})
    assert magnitudes(PARAMETERS, values).to_numpy() == pytest.approx(np.array([[1.0, 1.0, 1.0], [0.5, 0.5, 0.4]]))


def test_the_fit_finds_the_known_advantage_its_eaters_and_where_b_stops_being_better():
    c = paired_comparison(_analysis(), "a", "b", METRIC)
    assert (c.draws, c.a_stopped, c.b_stopped, c.both_stopped, c.n) == (40, 1, 2, 0, 37)
    assert c.decided == 40  # 37 paired differences, a's one stop and b's two
    assert c.intercept == pytest.approx(0.013, abs=1e-12) and c.r2 == pytest.approx(1.0)
    assert c.slopes["mass_error"] == pytest.approx(-0.004) and c.slopes["lag_s"] == pytest.approx(-0.02)
    assert abs(c.slopes["friction_scale"]) < 1e-12 and math.isnan(c.crossings["friction_scale"])
    assert c.crossings["lag_s"] == pytest.approx(0.65)  # 0.013 / 0.02: a 32.5 ms lag alone ends the advantage
    assert c.common_crossing == pytest.approx(0.013 / 0.024)
    assert c.strongest(2) == ["lag_s", "mass_error"]
    d = 0.026 - np.array([0.013 + 0.004 * abs(x) / 0.1 + 0.02 * lag / 0.05 for x, lag in zip(
        c_values("mass_error"), c_values("lag_s"))])
    assert c.b_wins == int((d > 0).sum()) + 1  # a's stop alone is b's win
    assert c.median_difference == pytest.approx(float(np.median(d)))


def c_values(name):
    table = _analysis().results
    rows = table[(table["run"] == "a")].set_index("sample")
    finished = [s for s in rows.index if s not in (3, 5, 6)]
    return rows.loc[finished, f"p:{name}"].to_numpy()


def test_an_unknown_label_or_pair_is_named(tmp_path, capsys):
    with pytest.raises(ValueError, match="'c' is not a run label"):
        paired_comparison(_analysis(), "a", "c", METRIC)
    assert main(["sweep", "analyse", str(tmp_path), "--pair", "a"]) == 2
    assert "--pair 'a': give two run labels as A:B" in capsys.readouterr().err


# --------------------------------------------------------------------------
# Two folders on the same draws (--baseline)
# --------------------------------------------------------------------------
def _folder(directory, labels, samples=None, change=None):
    """A sweep folder holding ``labels``' rows of :func:`_analysis` (``samples``: the ones it ran;
    ``change``: (sample, column, value) written instead of the drawn value)."""
    import json

    table = _analysis().results
    table = table[table["run"].isin(labels)].copy()
    if samples is not None:
        table = table[table["sample"].isin(samples)]
    if change is not None:
        sample, column, value = change
        table.loc[table["sample"] == sample, column] = value
    table.insert(0, "point", range(len(table)))
    table["error"] = ""
    directory.mkdir(parents=True)
    manifest = {"spec_name": directory.name, "design": {"kind": "monte_carlo", "seed": 7, "samples": 40},
                "parameters": PARAMETERS, "runs": [{"label": label} for label in labels], "metrics": [METRIC],
                "targets": [], "points": [{"point": int(p), "sample": int(s), "run": r}
                                          for p, s, r in zip(table["point"], table["sample"], table["run"])]}
    (directory / "sweep.json").write_text(json.dumps(manifest))
    table.to_csv(directory / "results.csv", index=False)
    return directory


def test_a_baseline_folder_on_the_same_draws_pairs_as_one_sweep_would(tmp_path):
    from shipcrane_drake.sweeps.paired import with_baseline
    from shipcrane_drake.sweeps.statistics import analyse_sweep

    here = analyse_sweep(_folder(tmp_path / "here", ["b"]))
    there = analyse_sweep(_folder(tmp_path / "there", ["a"], samples=range(30)))
    joined, record = with_baseline(here, there)
    assert (record.name, record.labels, record.shared_samples) == ("there", ["a"], 30)
    assert joined.run_labels == ["b"]  # the statistics per label stay this sweep's own
    c = paired_comparison(joined, "a", "b", METRIC)
    table = _analysis().results
    one = types.SimpleNamespace(results=table[table["sample"] < 30], parameters=PARAMETERS, metrics=[METRIC])
    same = paired_comparison(one, "a", "b", METRIC)
    assert (c.draws, c.n, c.b_wins, c.decided) == (same.draws, same.n, same.b_wins, same.decided)
    assert (c.draws, c.n, c.a_stopped, c.b_stopped) == (30, 27, 1, 2)  # samples 3 (a) and 5, 6 (b) stopped
    assert c.intercept == pytest.approx(same.intercept, rel=1e-12)


def test_a_baseline_of_other_draws_or_the_same_labels_is_refused(tmp_path):
    from shipcrane_drake.sweeps.paired import with_baseline
    from shipcrane_drake.sweeps.statistics import analyse_sweep

    here = analyse_sweep(_folder(tmp_path / "here", ["b"]))
    moved = analyse_sweep(_folder(tmp_path / "moved", ["a"], change=(7, "p:lag_s", 0.031)))
    with pytest.raises(ValueError, match=r"sample 7's lag_s is .* here and 0.031 there; the two sweeps did not"):
        with_baseline(here, moved)
    with pytest.raises(ValueError, match=r"run label\(s\) \['b'\] are in both sweeps"):
        with_baseline(here, analyse_sweep(_folder(tmp_path / "same", ["b"])))


def test_a_baseline_that_drew_other_parameters_is_refused_by_name(tmp_path):
    """Same samples, same values, but one parameter named otherwise: not the same draws."""
    import json

    from shipcrane_drake.sweeps.paired import with_baseline
    from shipcrane_drake.sweeps.statistics import analyse_sweep

    here = analyse_sweep(_folder(tmp_path / "here", ["b"]))
    folder = _folder(tmp_path / "there", ["a"])
    manifest = json.loads((folder / "sweep.json").read_text())
    manifest["parameters"][2] = dict(manifest["parameters"][2], name="delay_s")
    (folder / "sweep.json").write_text(json.dumps(manifest))
    table = pd.read_csv(folder / "results.csv").rename(columns={"p:lag_s": "p:delay_s"})
    table.to_csv(folder / "results.csv", index=False)
    with pytest.raises(ValueError, match=r"its parameters differ from this sweep's \(only here: \['lag_s'\], "
                                         r"only there: \['delay_s'\]\)"):
        with_baseline(here, analyse_sweep(folder))


def test_the_cli_pairs_across_folders_and_names_a_bad_baseline(tmp_path, capsys):
    here, there = _folder(tmp_path / "here", ["b"]), _folder(tmp_path / "there", ["a"])
    assert main(["sweep", "analyse", str(here), "--baseline", str(there), "--pair", "a:b"]) == 0
    text = (here / "sweep.md").read_text()
    assert "Run labels `a` are the sweep `there`" in text and "| a vs b |" in text
    assert main(["sweep", "analyse", str(here), "--baseline", str(tmp_path / "nowhere"), "--pair", "a:b"]) == 2
    assert "sweep analyse --baseline:" in capsys.readouterr().err
    assert main(["sweep", "analyse", str(here), "--baseline", str(there)]) == 2
    assert "give the labels to compare with --pair A:B" in capsys.readouterr().err


def test_a_shared_samples_choice_parameter_must_match_as_text():
    from shipcrane_drake.sweeps.paired import _same_values

    here = pd.Series(["sea_state", "custom", 0.5, 0.5])
    there = pd.Series(["sea_state", "thesis", 0.5, 0.6])
    assert _same_values(here, there).tolist() == [True, False, True, False]


@pytest.mark.parametrize("text, message", [
    ("{not json", r"sweep.json: not a readable sweep manifest"),
    ('{"design": {}, "parameters": [], "runs": [], "metrics": []}', r"sweep.json: not a sweep manifest \(missing points\)"),
    ("[1, 2]", r"sweep.json: not a sweep manifest \(missing design, parameters, runs, metrics, points\)"),
])
def test_a_folder_without_a_readable_manifest_is_refused_by_name(tmp_path, text, message):
    from shipcrane_drake.errors import UserInputError
    from shipcrane_drake.sweeps.statistics import read_manifest

    (tmp_path / "sweep.json").write_text(text)
    with pytest.raises(UserInputError, match=message):
        read_manifest(tmp_path)


def test_a_metric_the_sweep_did_not_record_is_named():
    with pytest.raises(ValueError, match=r"'mean_error_m' is not a metric of this sweep \(they are \['"):
        paired_comparison(_analysis(), "a", "b", "mean_error_m")
