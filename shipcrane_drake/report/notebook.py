"""Small helpers the notebooks share (no study logic lives in a notebook).

``SHIPCRANE_NOTEBOOK_SHORT=1`` in the environment selects quick mode
(:mod:`shipcrane_drake.studies.quick`: shortened runs), which the test suite
uses to execute every notebook.
"""

import os
import tempfile
from pathlib import Path

from shipcrane_drake.scenarios.scenario import load_scenario
from shipcrane_drake.studies.quick import apply_quick
from shipcrane_drake.studies.run import run_study


def short_mode() -> bool:
    return os.environ.get("SHIPCRANE_NOTEBOOK_SHORT", "") not in ("", "0")


def load_study(name: str):
    """The bundled scenario ``name``, shortened in short mode."""
    scenario = load_scenario(name)
    if short_mode():
        for variant in scenario.variants:
            apply_quick(scenario, variant)
    return scenario


def run_variants(name: str, variants=None) -> dict:
    """variant name -> StudyRun for the scenario's variants (or the named ones)."""
    scenario = load_study(name)
    chosen = [v for v in scenario.variants if variants is None or v.name in variants]
    return {v.name: run_study(scenario, v) for v in chosen}


def figure_folder(name: str) -> Path:
    """A folder for a notebook's figures (under the system temp dir)."""
    path = Path(tempfile.gettempdir()) / "shipcrane_notebooks" / name
    path.mkdir(parents=True, exist_ok=True)
    return path


def show_images(paths) -> None:
    """Shows the PNGs of ``paths`` in the notebook."""
    from IPython.display import Image, display  # deferred: IPython is there only inside a notebook

    for path in paths:
        if str(path).endswith(".png"):
            display(Image(filename=str(path)))
