"""Run the fast-path benchmarks (the same as ``sdrekit bench``) and save the figures as JSON.

Run from the repository root: ``python benchmarks/run.py [--quick] [--out benchmarks/last.json]``
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from sdrekit.cli import app

if __name__ == "__main__":
    args = sys.argv[1:]
    if "--out" in args:
        i = args.index("--out")
        args[i] = "--json"
    app(["bench", *args])
