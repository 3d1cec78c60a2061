"""The report's sea-state section (report/sea_state_sweeps.py): its rows and operating limits."""

import math

import pandas as pd
import pytest

from shipcrane_drake.report.committed_sweeps import committed_sweep_dir
from shipcrane_drake.report.document import Document
from shipcrane_drake.report.sea_state_sweeps import (
    SEA_STATE_SWEEPS,
    SeaStateRow,
    deck_motion,
    operating_limits,
    write_sea_state_section,
)


def _row(code, holds, n=5, variant="uncompensated"):
    return SeaStateRow("s", 90.0, code, "light", variant, "light_all", holds, n, 0.0, 1.0, 0.02, 0.03)


def test_the_limit_is_the_last_state_where_every_seed_holds():
    rows = [_row(4, 5), _row(5, 5), _row(6, 3), _row(7, 5), _row(8, 0)]
    (limit,) = operating_limits(rows)
    assert (limit["holds_up_to"], limit["first_miss"], limit["first_miss_rate"]) == (5, 6, "3/5")
    (none,) = operating_limits([_row(4, 5, variant="compensated"), _row(5, 5, variant="compensated")])
    assert (none["holds_up_to"], none["first_miss"]) == (5, None)
    (already,) = operating_limits([_row(4, 4), _row(5, 5)])
    assert (already["holds_up_to"], already["first_miss"]) == (None, 4)


def test_beam_seas_roll_the_deck_more_than_head_seas_and_more_in_higher_states():
    rolls = [deck_motion(code, 90.0)[0] for code in (4, 5, 6)]
    assert rolls == sorted(rolls) and rolls[0] > deck_motion(4, 150.0)[0]
    roll, vertical = deck_motion(6, 90.0)
    assert 10.0 < roll < 16.0 and 0.05 < vertical < 0.3  # Table 4.6's sinusoid is 13 deg


@pytest.fixture(scope="module")
def sea_state_section(tmp_path_factory):
    """The report's section, once for both sweeps; its figures are drawn by the report, not needed here."""
    doc = Document()
    summary = write_sea_state_section(doc, tmp_path_factory.mktemp("sea-states"), figures=False)
    return doc, summary


@pytest.mark.parametrize("name", SEA_STATE_SWEEPS)
def test_the_committed_sea_state_results_give_the_reports_limits(name, sea_state_section):
    folder = committed_sweep_dir(name)
    assert (folder / "results.csv").is_file(), f"{name}: its committed result is package data"
    doc, summary = sea_state_section
    table = pd.read_csv(folder / "results.csv")
    assert (table["status"] != "failed").all()
    rows = [r for r in summary["rows"] if r["sweep"] == name]
    assert sum(r["n"] for r in rows if r["target"] != "heavy_insertion") == len(table)
    for row in rows:  # each row's count is the table's own
        label = ("beam-" if name.endswith("beam") else "") + f"sea-state-{row['code']}-{row['task']}-{row['variant']}"
        ran = table[table["run"] == label]
        column = f"m:targets_judged[{row['target']}].meets_target"
        assert (row["holds"], row["n"]) == (int(ran[column].sum()), len(ran))
        assert math.isclose(row["max_peak_m"], ran[f"m:targets_judged[{row['target']}].peak_translational_error_m"].max())
    # Each operating-limit sentence, recomputed from the committed table: per task, variant and target,
    # the last sea state before the first one where a seed misses (the heavy A-E target, missed on the
    # fixed base too, gets none).
    heading = 90 if name.endswith("beam") else 150
    md = doc.markdown()
    labels = table["run"].str.extract(r"sea-state-(?P<code>\d+)-(?P<task>light|heavy)-(?P<arm>\w+)$")
    table = table.join(labels.astype({"code": int}))
    sentences = []
    for (task, variant), group in table.groupby(["task", "arm"]):
        for target in ("light_all",) if task == "light" else ("heavy_a_to_e", "heavy_insertion"):
            held = group.groupby("code")[f"m:targets_judged[{target}].meets_target"].agg(["sum", "count"])
            codes = list(held.index)
            rate = {c: f"{int(held.loc[c, 'sum'])}/{int(held.loc[c, 'count'])}" for c in codes}
            misses = [c for c in codes if held.loc[c, "sum"] < held.loc[c, "count"]]
            what = f"{task} task, {variant}, `{target}`, waves at {heading} deg: "
            if not misses:
                sentence = (f"every seed holds up to sea state {codes[-1]}, the highest run: no operating limit "
                            f"within states {codes[0]}-{codes[-1]}.")
            elif misses[0] == codes[0]:
                sentence = f"misses already at sea state {codes[0]} (the lowest run), {rate[codes[0]]} seeds hold."
            else:
                last = codes[codes.index(misses[0]) - 1]
                sentence = (f"every seed holds up to sea state {last}; at {misses[0]} {rate[misses[0]]} hold: "
                            f"**the operating limit is sea state {last}**.")
            if target == "heavy_a_to_e":
                assert f"- {what}" not in md
            else:
                assert f"- {what}{sentence}" in md
                sentences.append(what + sentence)
    assert len(sentences) == 3  # light compensated and uncompensated, heavy insertion
    # The committed results themselves: in beam seas the uncompensated light task holds up to sea state 4
    # (3 of 5 seeds at 5); in head seas (150 deg) every seed of every task holds up to state 8.
    limited = [s for s in sentences if "**the operating limit is" in s]
    if name.endswith("beam"):
        assert limited == ["light task, uncompensated, `light_all`, waves at 90 deg: every seed holds up to sea "
                           "state 4; at 5 3/5 hold: **the operating limit is sea state 4**."]
    else:
        assert limited == []
