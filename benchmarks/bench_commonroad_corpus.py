"""The CommonRoad corpus as one sweep, checked against its acceptance criteria.

    .venv/bin/python benchmarks/bench_commonroad_corpus.py --corpus DIR [--workers 2]
        [--out DIR] [--timeout S]

The sweep is ``sweeps/commonroad_corpus.toml`` with ``DIR`` (every ``*.xml`` in it) added to
its base, which already holds the CommonRoad file shipped with the tests (US 101) and the
paper's scenarios 1-3: both planners, Stanley, both traffic modes, on an embedded Dask
cluster (2 workers by default). Each CommonRoad file is read first, here: a file its reader
refuses (what ``testbench run`` refuses with exit status 2) or raises on (a traceback) is
counted and left out of the sweep, so the others still run; a file whose scenario is
already in (the same scenario id) is left out too. The paper's scenarios run in the same
sweep, side by side, as the reference for the planning time.

Printed: per CommonRoad file x planner x mode the status, whether the goal was reached, the
collision's kind, target and whether the ego was at fault, the minimum TTC, the median
planning cycle and the run's wall time (then the same for the reference runs); then the
counts and the acceptance criteria, each met or not:

* no traceback (sweep status ``error`` of any run, or the reader raising on a file) and
  no refused file;
* every CommonRoad run reaches its end or its goal (status ``completed``, or goal reached),
  counted over all runs and over the reactive ones (a replayed car cannot brake for the ego,
  so in replay a run can end rear-ended, not at fault);
* reactive traffic: no collision with the ego at fault, and the goal reached in >= 80 % of
  the runs whose goal is reachable (a goal time window that opens before the recording
  ends);
* replayed traffic: every collision carries its kind and its target;
* per planner, every CommonRoad run's median planning cycle within 3x the median over the
  paper scenarios' runs (printed: how many are above, the median ratio and the worst run).

Exit status 0 when every criterion is met, 1 when some is not (the list says which), 2 when
the sweep itself is refused. The sweep folder (``--out``, default a new temporary folder)
keeps ``run.json`` of each run, ``results.parquet``, ``summary.md`` and the report.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import tomllib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from testbench.campaigns.sweep.command import SweepOptions, run_spec
from testbench.campaigns.sweep.results import (
    CORPUS_COLUMNS,
    CorpusColumn,
    Row,
    Table,
    corpus_table,
    number_cell,
    read_table,
)
from testbench.campaigns.sweep.spec import COMMONROAD, expand_base, parse_sweep
from testbench.scenario import Scenario, ScenarioError
from testbench.scenario.sources import reader

ROOT = Path(__file__).resolve().parents[1]
SWEEP = ROOT / "sweeps" / "commonroad_corpus.toml"
GOAL_SHARE = 0.8  # of the reactive runs whose goal is reachable
PLAN_CYCLE_RATIO = 3.0  # CommonRoad median planning cycle / the paper scenarios'
COLUMNS = (*CORPUS_COLUMNS[:-1],
           CorpusColumn("plan cycle median [ms]", number_cell("plan_time_median_s", 1e3, 1)),
           CORPUS_COLUMNS[-1])


@dataclass(frozen=True)
class Corpus:
    """The sweep's base with the CommonRoad files the reader accepts (as paths), the files
    it refuses and those it raised on, each with its message, and whether each accepted
    scenario's goal is reachable (by scenario name)."""

    base: list[str]
    refused: list[tuple[Path, str]]
    crashed: list[tuple[Path, str]]
    reachable: dict[str, bool]


def goal_reachable(scenario: Scenario) -> bool:
    """Whether the run can reach the goal: it has one whose time window opens before the
    run ends."""
    goal = scenario.goal
    return goal is not None and any(s.t_min <= scenario.duration for s in goal.states)


def read_corpus(entries: Sequence[str]) -> Corpus:
    """Expand the base ``entries`` as the sweep does and read every CommonRoad file."""
    base, refused, crashed, reachable = [], [], [], {}
    for i, entry in enumerate(entries):
        found = expand_base(entry, SWEEP.parent, str(SWEEP), f"base[{i}]")
        if all(path.suffix != COMMONROAD for _, path in found):
            base.append(entry)
            continue
        for _, path in found:
            try:
                scenario = reader(path.suffix)(path)
            except ScenarioError as exc:
                refused.append((path, str(exc)))
                continue
            except Exception as exc:  # a reader bug: counted as a traceback, not fatal here
                crashed.append((path, f"{type(exc).__name__}: {exc}"))
                continue
            if scenario.name not in reachable:
                base.append(str(path.resolve()))
                reachable[scenario.name] = goal_reachable(scenario)
    return Corpus(base, refused, crashed, reachable)


@dataclass(frozen=True)
class Check:
    """One acceptance criterion: what it asks, what was found, whether it is met."""

    name: str
    found: str
    met: bool


def _median(rows: Sequence[Row], name: str) -> float | None:
    values = [float(r[name]) for r in rows if r.get(name) is not None]
    return statistics.median(values) if values else None


def acceptance(corpus: Corpus, rows: Sequence[Row]) -> list[Check]:
    """The acceptance criteria (module docstring) on the sweep's results ``rows``."""
    files = [r for r in rows if r["scenario"] in corpus.reachable]
    reference = [r for r in rows if r["scenario"] not in corpus.reachable]
    reactive = [r for r in files if r["traffic"] == "reactive"]
    errors = sum(r["status"] == "error" for r in rows) + len(corpus.crashed)
    ended = sum(r["status"] == "completed" or r.get("goal_reached") is True for r in files)
    reactive_ended = sum(r["status"] == "completed" or r.get("goal_reached") is True
                         for r in reactive)
    at_fault = sum(r.get("at_fault") is True for r in reactive)
    goals = [r for r in reactive if corpus.reachable[r["scenario"]]]
    reached = sum(r.get("goal_reached") is True for r in goals)
    hits = [r for r in files if r["traffic"] == "replay" and (r["status"] == "collision"
                                                              or (r.get("collisions") or 0) > 0)]
    unnamed = sum(r.get("collision_kind") is None or r.get("collision_target") is None
                  for r in hits)
    checks = [
        Check("tracebacks (sweep status error, reader raising) = 0", str(errors),
              errors == 0),
        Check("refused files (exit 2) = 0", str(len(corpus.refused)), not corpus.refused),
        Check("CommonRoad runs reaching their end or goal = all", f"{ended} of {len(files)}",
              bool(files) and ended == len(files)),
        Check("reactive: runs reaching their end or goal = all",
              f"{reactive_ended} of {len(reactive)}",
              bool(reactive) and reactive_ended == len(reactive)),
        Check("reactive: at-fault collisions = 0", str(at_fault), at_fault == 0),
        Check(f"reactive: goal reached >= {GOAL_SHARE:.0%} of reachable goals",
              f"{reached} of {len(goals)}" + (f" ({reached / len(goals):.0%})" if goals else ""),
              bool(goals) and reached >= GOAL_SHARE * len(goals)),
        Check("replay: collisions carrying kind and target = all",
              f"{len(hits) - unnamed} of {len(hits)}", unnamed == 0),
    ]
    for planner in dict.fromkeys(r["planner"] for r in rows):
        checks.append(_plan_cycle_check(planner, [r for r in files if r["planner"] == planner],
                                        [r for r in reference if r["planner"] == planner]))
    return checks


def _plan_cycle_check(planner: str, files: Sequence[Row], reference: Sequence[Row]) -> Check:
    """Every CommonRoad run's median planning cycle within :data:`PLAN_CYCLE_RATIO` x the
    median over the reference runs (``planner``'s runs both)."""
    name = f"{planner}: plan cycle median of each CommonRoad run <= {PLAN_CYCLE_RATIO:g}x " \
           "the TOML scenarios' median"
    ref = _median(reference, "plan_time_median_s")
    timed = [r for r in files if r.get("plan_time_median_s") is not None]
    if not ref or not timed:
        return Check(name, "n/a (no planning time to compare)", False)
    ratios = sorted((float(r["plan_time_median_s"]) / ref, r["run_id"], r["scenario"],
                     r["traffic"]) for r in timed)
    above = sum(ratio > PLAN_CYCLE_RATIO for ratio, *_ in ratios)
    worst, run_id, scenario, traffic = ratios[-1]
    return Check(name, f"TOML median {ref * 1e3:.1f} ms; {above} of {len(ratios)} runs above, "
                       f"median ratio {statistics.median(r[0] for r in ratios):.2f}x, worst "
                       f"{worst:.1f}x ({run_id} {scenario} {traffic})",
                 above == 0 and len(timed) == len(files))


def print_table(title: str, table: Table, out: Callable[[str], None]) -> None:
    """``table``'s runs per scenario x planner x mode, in aligned columns."""
    header, cells = corpus_table(table, COLUMNS)
    widths = [max(len(row[j]) for row in [header, *cells]) for j in range(len(header))]
    out(f"\n{title}")
    for row in [header, *cells]:
        out("  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip())


def main(argv: Sequence[str] | None = None) -> int:
    """Run the corpus sweep, print its table and counts; the exit status (docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--corpus", type=Path, required=True,
                        help="folder of CommonRoad .xml files")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=None,
                        help="sweep folder, new or empty (default: a new temporary folder)")
    parser.add_argument("--timeout", type=float, default=600.0, help="per run [s]")
    args = parser.parse_args(argv)
    data = tomllib.loads(SWEEP.read_text())
    try:
        corpus = read_corpus([str(args.corpus.resolve()), *data["base"]])
        spec = parse_sweep({**data, "base": corpus.base}, SWEEP)
        out = args.out or Path(tempfile.mkdtemp(prefix="commonroad_corpus-"))
        outcome = run_spec(spec, SweepOptions(out=out, workers=args.workers, keep="summary",
                                              timeout=args.timeout))
    except ScenarioError as exc:
        print(f"sweep refused: {exc}", file=sys.stderr)
        return 2
    table = read_table(outcome.folder)
    files = [r for r in table.rows if r["scenario"] in corpus.reachable]
    print(f"sweep folder: {outcome.folder} ({outcome.finished} of {outcome.total} runs)")
    print_table("CommonRoad files", Table(table.columns, tuple(files)), print)
    print_table("Reference: the paper's scenarios", Table(table.columns, tuple(
        r for r in table.rows if r["scenario"] not in corpus.reachable)), print)
    for path, message in corpus.refused:
        print(f"refused: {path.name}: {message}")
    for path, message in corpus.crashed:
        print(f"reader raised: {path.name}: {message}")
    checks = acceptance(corpus, table.rows)
    print("\nAcceptance")
    for check in checks:
        print(f"  [{'met' if check.met else 'NOT MET'}] {check.name}: {check.found}")
    failed = [c.name for c in checks if not c.met]
    if failed or outcome.interrupted:
        print("\nnot met: " + "; ".join(failed or ["the sweep was interrupted"]))
        return 1
    print("\nevery criterion met")
    return 0


if __name__ == "__main__":
    sys.exit(main())
