"""One sweep run as the worker executes it (the plain function Dask ships): the run folder
is committed whole, a timeout keeps what the run had, and ``--resume`` keeps only runs that
ended on their own."""

import json
from pathlib import Path

import pytest

from testbench.sweep.runs import resolve
from testbench.sweep.spec import load_sweep
from testbench.sweep.task import SWEEP_RUN_JSON, finished, run_one

pytestmark = pytest.mark.slow
SMOKE = Path(__file__).resolve().parents[2] / "sweeps" / "smoke.toml"


def test_timeout_stops_the_run_keeps_its_run_json_and_is_rerun_on_resume(tmp_path):
    run = resolve(load_sweep(SMOKE))[0]
    result = run_one(run, tmp_path, timeout=0.01)
    assert result.status == "timeout"
    assert "RunTimeout" in result.message and "wall-time limit of 0.01 s" in result.message
    info = json.loads((tmp_path / run.run_id / "run.json").read_text())
    assert info["status"] == "aborted" and info["metrics"]["sim_time_s"] < 5.0
    sweep_info = json.loads((tmp_path / run.run_id / SWEEP_RUN_JSON).read_text())
    assert sweep_info["status"] == "timeout"
    assert finished(tmp_path, run.run_id) is None  # --resume runs it again
    assert not list(tmp_path.glob(".*.partial"))


def test_a_finished_run_is_kept_on_resume_with_its_metrics(tmp_path):
    run = resolve(load_sweep(SMOKE))[4]
    result = run_one(run, tmp_path, keep="summary")
    assert result.status == "completed" and result.metrics["sim_time_s"] == 5.0
    assert {p.name for p in (tmp_path / run.run_id).iterdir()} == {"run.json", SWEEP_RUN_JSON}
    assert finished(tmp_path, run.run_id) == result
    (tmp_path / run.run_id / "run.json").write_text('{"status": "compl')  # truncated
    assert finished(tmp_path, run.run_id) is None
