"""Regenerate ``data/paper_metrics.json``, the pin of ``test_pinned_metrics.py``.

Run it only together with an intended behaviour change (see that test's docstring):

    .venv/bin/python tests/testbench/pin_paper_metrics.py
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from paper_runs import COMBINATIONS, pinned_metrics, run_key, simulate

from testbench.run import package_versions

PIN_FILE = Path(__file__).parent / "data" / "paper_metrics.json"


def main() -> None:
    runs = {}
    for combination in COMBINATIONS:
        sys.stderr.write(f"pin: {run_key(*combination)}\n")
        runs[run_key(*combination)] = pinned_metrics(simulate(*combination))
    PIN_FILE.write_text(json.dumps({"versions": package_versions(), "runs": runs}, indent=1,
                                   sort_keys=True) + "\n")
    sys.stderr.write(f"pin: wrote {PIN_FILE}\n")


if __name__ == "__main__":
    main()
