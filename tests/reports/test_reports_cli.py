"""``testbench report`` from the command line: chosen snapshot instants, bad input."""

from __future__ import annotations

from PIL import Image
from synthetic_report_runs import write_synthetic_run

from reports.figures import DPI
from reports.snapshot import snapshot_figsize
from testbench.cli import main


def test_snapshot_times_choose_the_panels(tmp_path):
    run = write_synthetic_run(tmp_path / "run", "scenario1", "proposed", duration=3.0)
    out = tmp_path / "out"
    argv = ["report", str(run), "--out", str(out), "--snapshot-times", "0.5", "1.0", "2.5"]
    assert main(argv) == 0
    width, height = snapshot_figsize(3)
    with Image.open(out / "scenario1" / "snapshot_proposed.png") as png:
        assert png.size == (round(width * DPI), round(height * DPI))  # three panels
    assert (out / "report.pdf").is_file()


def test_a_missing_file_in_a_run_folder_exits_2_naming_it(tmp_path, capsys):
    run = write_synthetic_run(tmp_path / "run", "scenario1", "proposed", duration=2.0)
    (run / "targets.csv").unlink()
    assert main(["report", str(run), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "targets.csv: file is missing" in err and "Traceback" not in err
