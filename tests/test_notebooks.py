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
