#!/usr/bin/env bash
# Set up and run the main job: both planners with both drivers on the paper's three scenarios
# with the FMU vehicle, the Table 2 comparison and the PDF report.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/testbench compare scenario1 scenario2 scenario3 --out runs/paper "$@"
