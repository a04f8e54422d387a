#!/usr/bin/env bash
# Set up and run the checks: ruff, then the test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/ruff check .
# two workers (pytest-xdist); modules that share a session fixture's runs stay on one worker
# (their xdist_group marks), so the paper runs and the report are computed once
.venv/bin/python -m pytest -q -n 2 --dist loadgroup "$@"
