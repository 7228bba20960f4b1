"""What every example shares: where its figures go, whether to run small, where the models are.

The output folder is the first command-line argument, else ``$CASCADE_SIM_EXAMPLE_OUT``, else
``out/examples``; each example writes into its own subfolder.  ``CASCADE_SIM_EXAMPLE_SMALL=1``
runs with small sizes (coarse sweeps, short runs: the test suite runs the examples so).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MODELS = ROOT / "models"
SCENARIOS = ROOT / "scenarios"
SMALL = os.environ.get("CASCADE_SIM_EXAMPLE_SMALL", "") not in ("", "0")


def out_dir(name: str) -> Path:
    """The example's figure folder (created)."""
    base = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("CASCADE_SIM_EXAMPLE_OUT", "out/examples")
    d = Path(base) / name
    d.mkdir(parents=True, exist_ok=True)
    return d


def pyplot():
    """matplotlib's pyplot on the Agg backend (files only)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
