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
