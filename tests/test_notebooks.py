"""Every notebook executes (short mode), so none can rot."""

from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parent.parent / "notebooks").glob("*.ipynb"))

nbformat = pytest.importorskip("nbformat", reason="notebook tests need the [test] extras (nbformat, nbclient, ipykernel)")
nbclient = pytest.importorskip("nbclient", reason="notebook tests need the [test] extras")


def test_there_is_a_notebook_per_study():
    names = " ".join(p.name for p in NOTEBOOKS)
    for study in ("tour", "heavy", "light", "resolution", "repeatability", "ship", "friction"):
        assert study in names


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_runs(path, monkeypatch):
    monkeypatch.setenv("SHIPCRANE_NOTEBOOK_SHORT", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    notebook = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(notebook, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}})
    client.execute()
    errors = [o for c in notebook.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_tells_its_story_and_carries_its_outputs(path):
    """Read on a code host without running: words between the cells, the stored results, small figures."""
    notebook = nbformat.read(path, as_version=4)
    markdown = "\n".join(c.source for c in notebook.cells if c.cell_type == "markdown")
    assert markdown.startswith("# ") and not markdown.startswith("# #")
    if not path.name.startswith("00_"):
        for heading in ("**What the thesis did.**", "**What we run.**", "**What it costs:**",
                        "## The result against the thesis", "## What it means, and where we depart"):
            assert heading in markdown, heading
    code = [c for c in notebook.cells if c.cell_type == "code"]
    assert code and all(c.get("execution_count") for c in code), "run it and store the outputs"
    assert not any(o.output_type == "error" for c in code for o in c.outputs)
    assert "Short mode" not in str([c.outputs for c in code]), "stored outputs must come from the full runs"
    assert path.stat().st_size < 1_500_000


@pytest.mark.parametrize("path", [p for p in NOTEBOOKS if "run_variants(" in p.read_text()], ids=lambda p: p.name)
def test_notebook_states_what_its_runs_cost(path):
    """The "What it costs" line counts the runs the notebook makes (every variant of its scenario) and their
    simulated seconds: a variant added to the scenario makes the old line fail."""
    import re

    from shipcrane_drake.report.notebook import cost_sentence

    notebook = nbformat.read(path, as_version=4)
    code = "\n".join(c.source for c in notebook.cells if c.cell_type == "code")
    (name,) = set(re.findall(r"run_variants\(['\"]([\w-]+)['\"]", code))
    lines = [line for c in notebook.cells if c.cell_type == "markdown" for line in c.source.splitlines()
             if line.startswith("**What it costs:**")]
    assert lines == [cost_sentence(name)]
    stored = "".join(o.get("text", "") for c in notebook.cells if c.cell_type == "code" for o in c.outputs)
    runs = re.findall(r"^--- [\w-]+: ([0-9.]+) s simulated", stored, re.M)
    assert f"{len(runs)} run(s), {sum(map(float, runs)):.0f} simulated seconds" in lines[0]  # as stored
