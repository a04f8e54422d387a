"""The ``testbench`` command line (docs/design.md, "Command line").

Exit status: 0 success, 1 a run ended in collision or abort (its results are written),
2 bad input (the message names the file, the key and what was expected; no traceback).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from testbench import scenario as scenarios
from testbench.config.planners import SHIPPED, folder_name, load_factory
from testbench.driver.lateral import CONTROLLERS
from testbench.scenario import Scenario
from testbench.scenario.profiles import load_profile, shipped_profiles, with_profile
from testbench.scenario.traffic import TRAFFIC_MODES

if TYPE_CHECKING:
    from testbench.fmi.engine import SystemSpec
    from testbench.run import RunOutcome

EXIT_OK, EXIT_RUN_FAILED, EXIT_BAD_INPUT = 0, 1, 2
DESCRIPTION = ("Closed-loop testbench for automated-driving path planning: run scenarios, "
               "compare planners, report, sweep, fuzz and benchmark.")
PROGRESS_INTERVAL = 2.0  # [s] wall time between progress lines on stderr


class UsageError(ValueError):
    """Bad command-line input (exit status 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(f"{self.prog}: {message}")


def _progress(label: str) -> Callable[[float, float], None]:
    """A callback printing ``label: t / duration`` every PROGRESS_INTERVAL wall seconds."""
    start = time.perf_counter()
    last = [start]

    def report(t: float, duration: float) -> None:
        now = time.perf_counter()
        if now - last[0] >= PROGRESS_INTERVAL:
            last[0] = now
            sys.stderr.write(f"{label}: {t:5.1f} / {duration:g} s simulated "
                             f"({now - start:.1f} s wall)\n")

    return report


def _run_one(scenario: Scenario, planner: str, vehicle_kind: str | None, fmu_map: Path | None,
             controller: str, out_dir: Path, exchange: str = "sequential") -> str:
    from testbench.run import execute
    from vehicle.factory import make_vehicle  # FMPy is loaded only for a run

    spec = scenario.vehicle.overridden(vehicle_kind, fmu_map)
    vehicle = make_vehicle(spec.kind, spec.fmu_map, dict(spec.parameters))
    try:
        outcome = execute(scenario, planner, vehicle, spec.kind, controller, out_dir,
                          _progress(f"{scenario.name}/{planner}"), exchange)
    finally:
        vehicle.close()
    _report_outcome(scenario, planner, outcome)
    return outcome.status


def _report_outcome(scenario: Scenario, planner: str, outcome: RunOutcome) -> None:
    m = outcome.metrics
    sys.stderr.write(
        f"{scenario.name}/{planner}: {outcome.status} ({outcome.message}); min gap "
        f"{m['min_gap_m']:.2f} m, plan {m['plan_time_mean_s'] * 1e3:.2f} ms/cycle, "
        f"real-time factor {m['real_time_factor']:.1f}; written to {outcome.run_dir}\n"
    )


def _system_spec(args: argparse.Namespace, scenario: Scenario) -> SystemSpec:
    """The system of FMUs for ``scenario`` with the planner, driver and vehicle options of
    ``args`` (``run --engine libcosim``, ``export --to ssp``): refused, before anything is
    built, when an option cannot reach the FMUs."""
    from fmus.build import build_fmu, default_fmu_dir
    from testbench.fmi.engine import SystemSpec
    from vehicle.factory import make_vehicle
    from vehicle.fmu_map import load_mapping

    for flag, given in (("--seed", getattr(args, "seed", None) is not None),
                        ("--oncoming-lanes", args.oncoming_lanes)):
        if given:
            raise UsageError(f"{flag}: the FMUs read the scenario file itself, without "
                             f"{flag}; expected it only with --engine builtin")
    vehicle = scenario.vehicle.overridden(args.vehicle, args.fmu_map)
    if vehicle.kind == "twotrack":
        raise UsageError("--vehicle twotrack: the Python model is no FMU; expected "
                         "twotrack-fmu or a path to an .fmu file for a system of FMUs")
    model = make_vehicle(vehicle.kind, vehicle.fmu_map, dict(vehicle.parameters))
    geometry, model_name = model.geometry, model.name
    model.close()
    fmu = build_fmu() if vehicle.kind == "twotrack-fmu" else Path(vehicle.kind).resolve()
    name = args.scenario
    scenario_file = name if name in scenarios.shipped() else str(Path(name).resolve())
    return SystemSpec(
        scenario, scenario_file, args.planner, args.planner_profile or "", args.controller,
        fmu, load_mapping(vehicle.fmu_map) if vehicle.fmu_map is not None else None,
        tuple(sorted(vehicle.parameters.items())), geometry, default_fmu_dir(), model_name,
        vehicle.kind, getattr(args, "max_targets", 0))


def cmd_list(args: argparse.Namespace) -> int:
    """Print the shipped scenarios and their files."""
    del args
    for name, path in scenarios.shipped().items():
        sc = scenarios.load(name)
        print(f"{name:12s} {sc.duration:5.0f} s  {sc.description}\n{'':12s} {path}")
    return EXIT_OK


def _shown(path: Path) -> str:
    """``path`` for a message, shortened when absurdly long."""
    text = str(path)
    return text if len(text) <= 200 else f"{text[:100]}...({len(text)} characters)"


def prepare_out_dir(path: Path) -> Path:
    """Create the output folder ``path`` and make sure it can be written, before any
    simulation starts (a bad ``--out`` found after a long run would lose its results)."""
    try:
        if path.exists() and not path.is_dir():
            raise UsageError(f"{_shown(path)}: --out: expected a directory, but it is a file")
        parent = path
        while not parent.exists() and parent != parent.parent:
            parent = parent.parent
        if not parent.is_dir():
            raise UsageError(f"{_shown(path)}: --out: expected a directory that can be "
                             f"created, but {_shown(parent)} is a file")
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".testbench-write-check"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise UsageError(f"{_shown(path)}: --out: expected a directory that can be created and "
                         f"written ({exc.strerror})") from None
    return path


def _with_seed(scenario: Scenario, seed: int | None) -> Scenario:
    return scenario if seed is None else dataclasses.replace(scenario, seed=seed)


def _with_profile(scenario: Scenario, profile: str | None) -> Scenario:
    return scenario if profile is None else with_profile(scenario, load_profile(profile))


def _with_traffic(scenario: Scenario, traffic: str | None) -> Scenario:
    """``--traffic`` over the scenario's ``traffic`` (None keeps the scenario's)."""
    return scenario if traffic is None else dataclasses.replace(scenario, traffic=traffic)


def _load(name: str, oncoming_lanes: bool) -> Scenario:
    """The scenario ``name``; with ``--oncoming-lanes`` a CommonRoad file read with the
    adjacent oncoming lanes beside its route as lanes (docs/commonroad.md, "Oncoming lanes")."""
    if not oncoming_lanes:
        return scenarios.load(name)
    path = scenarios.resolve_path(name)
    if path.suffix != ".xml":
        raise scenarios.ScenarioError(str(path), "--oncoming-lanes",
                                      "a CommonRoad .xml scenario (a TOML road has no "
                                      "oncoming lanes: all its lanes run the ego's way)")
    from testbench.commonroad import read_scenario  # commonroad-io only when asked for

    return read_scenario(path, oncoming_lanes=True)


def cmd_run(args: argparse.Namespace) -> int:
    """Run one scenario into one run folder."""
    scenario = _with_traffic(_with_profile(_with_seed(_load(args.scenario, args.oncoming_lanes),
                                                      args.seed),
                                           args.planner_profile), args.traffic)
    load_factory(args.planner)  # an unknown planner is bad input before any work starts
    out = prepare_out_dir(Path(args.out) if args.out else Path("runs") / scenario.name
                          / folder_name(args.planner))
    if args.engine == "libcosim":
        from testbench.fmi.engine import run_libcosim

        spec = _system_spec(args, scenario)
        outcome = run_libcosim(spec, out)
        _report_outcome(scenario, args.planner, outcome)
        return EXIT_OK if outcome.status == "completed" else EXIT_RUN_FAILED
    status = _run_one(scenario, args.planner, args.vehicle, args.fmu_map, args.controller, out,
                      args.exchange)
    return EXIT_OK if status == "completed" else EXIT_RUN_FAILED


def cmd_compare(args: argparse.Namespace) -> int:
    """The planners (by default the shipped pair) on each scenario with each driver into
    ``OUT/<controller>/<scenario>/<planner>``, then the report (Table 2 with one column per
    driver) into ``OUT/report``."""
    loaded = [_with_traffic(_with_profile(_load(name, args.oncoming_lanes),
                                          args.planner_profile), args.traffic)
              for name in args.scenarios]
    planners = [name for name in args.planners.split(",") if name]
    if not planners:
        raise UsageError(f"--planners {args.planners!r}: expected comma-separated planner names")
    for planner in planners:
        load_factory(planner)
    out = Path(args.out)
    runs = [(out / controller / scenario.name / folder_name(planner), controller, scenario,
             planner)
            for controller in dict.fromkeys(args.controller) for scenario in loaded
            for planner in planners]
    for run_dir in [*(run[0] for run in runs), out / "report"]:  # all checked before any run
        prepare_out_dir(run_dir)
    failed = False
    for run_dir, controller, scenario, planner in runs:
        status = _run_one(scenario, planner, args.vehicle, args.fmu_map, controller, run_dir)
        failed = failed or status != "completed"
    run_dirs = [run[0] for run in runs]
    _build_report(run_dirs, out / "report", args.snapshot_times)
    return EXIT_RUN_FAILED if failed else EXIT_OK


def _build_report(run_dirs: list[Path], out_dir: Path, snapshot_times: list[float] | None
                  ) -> None:
    from reports.build import build_report  # matplotlib is loaded only for reports

    pdf = build_report(run_dirs, out_dir, snapshot_times=snapshot_times)
    sys.stderr.write(f"report written to {pdf}\n")


def cmd_report(args: argparse.Namespace) -> int:
    """Figures and PDF from existing run folders."""
    run_dirs = [Path(p) for p in args.run_dirs]
    for run_dir in run_dirs:
        if not run_dir.is_dir():
            raise UsageError(f"{run_dir}: not a directory; expected a run folder")
    _build_report(run_dirs, Path(args.out), args.snapshot_times)
    return EXIT_OK


def cmd_bench(args: argparse.Namespace) -> int:
    """Planner timings and co-simulation speed."""
    from testbench.bench.suite import format_table, run_bench

    results = run_bench(progress=lambda line: sys.stderr.write(line + "\n"))
    print(json.dumps(results, indent=2, sort_keys=True) if args.json else format_table(results))
    return EXIT_OK


def _one_cluster(args: argparse.Namespace, prefix: str, work: str) -> None:
    """Refuse ``--workers`` (the embedded cluster's size) together with ``--scheduler``."""
    if args.scheduler is not None and args.workers is not None:
        raise UsageError(f"{prefix}--workers sizes the embedded cluster; with --scheduler the "
                         f"cluster's own workers run the {work}")


def cmd_fuzz(args: argparse.Namespace) -> int:
    """Generate N survivable random scenarios, run them, print the outcome counts."""
    from testbench.campaigns.fuzz import campaign
    from testbench.campaigns.fuzz.generator import FuzzSettings

    if args.n < 1 or args.n > 100_000:
        raise UsageError(f"testbench fuzz: N: expected 1..100000 scenarios, got {args.n}")
    if not 1.0 <= args.duration <= scenarios.MAX_DURATION:
        raise UsageError(f"testbench fuzz: --duration: expected 1..{scenarios.MAX_DURATION:g} s,"
                         f" got {args.duration:g}")
    _one_cluster(args, "testbench fuzz: ", "campaign")
    if args.workers is not None and not 1 <= args.workers <= 1024:
        raise UsageError(f"testbench fuzz: --workers: expected 1..1024, got {args.workers}")
    out = prepare_out_dir(Path(args.out))
    paths = campaign.write_scenarios(args.n, args.seed, out / "scenarios",
                                     FuzzSettings(duration=args.duration))
    runs = campaign.run_list(paths, args.planner or list(SHIPPED),
                             args.controller or list(CONTROLLERS), args.vehicle)
    sys.stderr.write(f"fuzz: {len(paths)} scenarios in {out / 'scenarios'}, {len(runs)} runs\n")
    records = campaign.execute(runs, out / "runs", args.workers, args.scheduler)
    campaign.write_results(out / "results.csv", runs, records, out / "runs")
    for key, counts in campaign.outcome_counts(runs, records).items():
        print(f"{key:26s} " + ", ".join(f"{status} {n}" for status, n in sorted(counts.items())))
    for r in records:
        if r.status != "completed":
            print(f"{r.status}: {r.run_id}: {r.message}")
    print(f"results written to {out / 'results.csv'}")
    if len(records) < len(runs):
        print(f"interrupted: {len(runs) - len(records)} runs did not finish")
        return EXIT_RUN_FAILED
    return EXIT_OK if all(r.status == "completed" for r in records) else EXIT_RUN_FAILED


def cmd_fmu(args: argparse.Namespace) -> int:
    """Build the bundled FMU, a planner FMU or a scenario's traffic FMU, or check an FMU
    against the vehicle interface."""
    from fmus.build import build_fmu, default_fmu_dir
    from vehicle.fmu_check import check_fmu
    from vehicle.fmu_map import load_mapping

    if args.fmu_command == "build":
        path = build_fmu(force=args.force)
        print(path)
        return EXIT_OK
    if args.fmu_command == "build-planner":
        from testbench.fmi.planner import PlannerBuild, build_planner_fmu

        build = PlannerBuild(args.planner, args.planner_profile or "", args.controller,
                             args.max_targets, args.path_points)
        out = args.out or default_fmu_dir() / f"planner_{folder_name(args.planner)}_" \
                                              f"{args.controller}.fmu"
        print(build_planner_fmu(build, out, force=args.force))
        return EXIT_OK
    if args.fmu_command == "build-traffic":
        from testbench.fmi.traffic import build_traffic_fmu  # pythonfmu only when needed

        out = args.out or default_fmu_dir() / f"traffic_{Path(args.scenario).stem}.fmu"
        print(build_traffic_fmu(out, args.scenario, args.traffic or "", args.max_targets,
                                force=args.force))
        return EXIT_OK
    fmu = Path(args.fmu)
    if not fmu.is_file():
        raise UsageError(f"{fmu}: file not found; expected an FMI 2.0 .fmu file")
    mapping = load_mapping(args.fmu_map) if args.fmu_map is not None else None
    problems = check_fmu(fmu, mapping, counterpart=args.role == "planner")
    for problem in problems:
        print(f"{fmu}: {problem}")
    if problems:
        return EXIT_BAD_INPUT
    print(f"{fmu}: OK")
    return EXIT_OK


def cmd_export(args: argparse.Namespace) -> int:
    """A TOML scenario (or a run folder of one) as a CommonRoad scenario file, or a run of a
    CommonRoad scenario as a CommonRoad solution file."""
    if args.to == "ssp":
        from testbench.fmi.engine import testbench_system
        from testbench.fmi.ssp import write_ssp

        scenario = _with_traffic(_with_profile(_load(args.scenario, args.oncoming_lanes),
                                               args.planner_profile), args.traffic)
        out = write_ssp(testbench_system(_system_spec(args, scenario)), Path(args.out))
        sys.stderr.write(f"{args.scenario}: written as SSP system to {out}\n")
        return EXIT_OK
    if args.to == "commonroad-solution":
        from testbench.commonroad.solution import export_solution  # commonroad-io when needed

        out = export_solution(Path(args.scenario), Path(args.out))
        sys.stderr.write(f"{args.scenario}: written as CommonRoad solution to {out}\n")
        return EXIT_OK
    from testbench.commonroad import export_commonroad  # commonroad-io only when needed

    out = export_commonroad(args.scenario, Path(args.out))
    sys.stderr.write(f"{args.scenario}: written as CommonRoad scenario to {out}\n")
    return EXIT_OK


def cmd_sweep(args: argparse.Namespace) -> int:
    """Many runs from one sweep file on Dask distributed, with a verdict per run."""
    from testbench.campaigns.sweep.command import SweepOptions, run_sweep

    _one_cluster(args, "", "sweep")
    outcome = run_sweep(Path(args.sweep), SweepOptions(
        out=Path(args.out) if args.out else None, workers=args.workers,
        scheduler=args.scheduler, resume=args.resume, keep=args.keep, timeout=args.timeout))
    state = "interrupted" if outcome.interrupted else "done"
    sys.stderr.write(f"sweep {state}: {outcome.finished} of {outcome.total} runs, "
                     f"{outcome.passed} passed; results in {outcome.folder}\n")
    all_passed = not outcome.interrupted and outcome.passed == outcome.total
    return EXIT_OK if all_passed else EXIT_RUN_FAILED


def cmd_sweep_report(args: argparse.Namespace) -> int:
    """The sweep report (PNG + PDF) from a sweep folder's results."""
    from testbench.campaigns.sweep.command import REPORT, build_sweep_report

    folder = Path(args.sweep_dir)
    pdf = build_sweep_report(folder, Path(args.out) if args.out else folder / REPORT)
    sys.stderr.write(f"sweep report written to {pdf}\n")
    return EXIT_OK


def _positive(kind: type[int] | type[float]) -> Callable[[str], float]:
    def parse(text: str) -> float:
        value = kind(text)
        if not value > 0:
            raise argparse.ArgumentTypeError(f"expected a number > 0, got {text}")
        return value

    return parse


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand."""
    parser = _Parser(prog="testbench", description=DESCRIPTION)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sub.add_parser("list", help="scenarios shipped and where their files are").set_defaults(
        func=cmd_list)

    def vehicle_options(p: argparse.ArgumentParser) -> None:
        p.add_argument("--vehicle", default=None,
                       help="twotrack, twotrack-fmu or a path to an .fmu (default: the "
                            "scenario's [vehicle] kind, else twotrack-fmu)")
        p.add_argument("--fmu-map", type=Path, default=None, help="signal mapping TOML")
        p.add_argument("--planner-profile", default=None, metavar="NAME|PATH",
                       help="planner overrides laid over the scenario's: a shipped profile "
                            f"({', '.join(shipped_profiles())}) or a TOML file")
        p.add_argument("--traffic", default=None, choices=TRAFFIC_MODES,
                       help="replayed targets: replay their recordings, or reactive (IDM "
                            "behind the ego on their recorded paths); default the "
                            "scenario's traffic, else replay")
        p.add_argument("--oncoming-lanes", action="store_true",
                       help="CommonRoad files: the oncoming lanes next to the route become "
                            "lanes the planners may pass through (their vehicles stay "
                            "targets); default off")

    def snapshot_option(p: argparse.ArgumentParser) -> None:
        p.add_argument("--snapshot-times", type=float, nargs="+", default=None, metavar="T",
                       help="instants [s] of the Fig. 2 planning snapshots (default: around "
                            "the lane changes)")

    run = sub.add_parser("run", help="run one scenario")
    run.add_argument("scenario", help="shipped name, TOML file or CommonRoad .xml file")
    run.add_argument("--planner", default="proposed",
                     help="a registered planner (entry-point group frenet_mpc_testbench.planners) "
                          "or package.module:Factory (default proposed)")
    vehicle_options(run)
    run.add_argument("--controller", default="stanley", choices=list(CONTROLLERS))
    run.add_argument("--out", default=None, help="run folder (default runs/SCENARIO/PLANNER)")
    run.add_argument("--seed", type=int, default=None)
    run.add_argument("--engine", default="builtin", choices=["builtin", "libcosim"],
                     help="what steps the closed loop: the built-in loop, or libcosim "
                          "running the vehicle, planner and traffic FMUs (default builtin)")
    run.add_argument("--exchange", default="sequential", choices=["sequential", "jacobi"],
                     help="built-in loop: the vehicle applies each command in the step it "
                          "was computed (sequential), or one step later as an FMI master "
                          "does (jacobi; what --engine libcosim does); default sequential")
    run.set_defaults(func=cmd_run)

    compare = sub.add_parser("compare", help="both planners on each scenario + report")
    compare.add_argument("scenarios", nargs="+")
    compare.add_argument("--planners", default=",".join(SHIPPED),
                         help=f"comma-separated planners to run (default {','.join(SHIPPED)})")
    compare.add_argument("--out", default="runs/compare")
    vehicle_options(compare)
    compare.add_argument("--controller", nargs="+", default=sorted(CONTROLLERS),
                         choices=sorted(CONTROLLERS),
                         help="drivers to run, each with both planners (default: all)")
    snapshot_option(compare)
    compare.set_defaults(func=cmd_compare)

    report = sub.add_parser("report", help="PNG figures + PDF from run folders")
    report.add_argument("run_dirs", nargs="+")
    report.add_argument("--out", default="runs/report")
    snapshot_option(report)
    report.set_defaults(func=cmd_report)

    bench = sub.add_parser("bench", help="planner timings and co-simulation speed")
    bench.add_argument("--json", action="store_true", help="JSON alone on stdout")
    bench.set_defaults(func=cmd_bench)

    export = sub.add_parser("export", help="a TOML scenario or run folder as a CommonRoad file")
    export.add_argument("scenario", help="shipped name, TOML file, or a run folder of one (then "
                                         "the targets' driven trajectories are written)")
    export.add_argument("--to", required=True,
                        choices=["commonroad", "commonroad-solution", "ssp"],
                        help="output format: a CommonRoad scenario, the ego's driven "
                             "trajectory of a run of a CommonRoad scenario as a solution, or "
                             "the scenario's closed loop as an SSP system of FMUs")
    export.add_argument("out", help="output .xml file (.ssp for --to ssp)")
    export.add_argument("--planner", default="proposed", help="--to ssp: the planner FMU's "
                                                              "planner (default proposed)")
    export.add_argument("--controller", default="stanley", choices=list(CONTROLLERS),
                        help="--to ssp: the planner FMU's lateral controller")
    export.add_argument("--max-targets", type=_positive(int), default=32,
                        help="--to ssp: target slots of the planner and traffic FMUs, at least "
                             "the scenario's targets (default 32)")
    vehicle_options(export)
    export.set_defaults(func=cmd_export)

    sweep = sub.add_parser("sweep", help="many runs from a sweep file, on Dask distributed")
    sweep.add_argument("sweep", help="sweep file (TOML, see docs/sweeps.md)")
    sweep.add_argument("--workers", type=_positive(int), default=None,
                       help="worker processes of the embedded cluster (default: one per core)")
    sweep.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                       help="submit to this running Dask scheduler instead")
    sweep.add_argument("--out", default=None, help="sweep folder (default runs/sweeps/NAME)")
    sweep.add_argument("--resume", action="store_true",
                       help="finish the sweep in --out, skipping the runs already there")
    sweep.add_argument("--keep", choices=("full", "summary"), default="full",
                       help="summary: keep only run.json of each run (default full)")
    sweep.add_argument("--timeout", type=_positive(float), default=600.0, metavar="S",
                       help="wall-time limit of each run [s] (default 600)")
    sweep.set_defaults(func=cmd_sweep)

    sweep_report = sub.add_parser("sweep-report", help="PNG figures + PDF of a sweep folder")
    sweep_report.add_argument("sweep_dir")
    sweep_report.add_argument("--out", default=None, help="default SWEEP_DIR/report")
    sweep_report.set_defaults(func=cmd_sweep_report)

    fuzz = sub.add_parser("fuzz", help="N seeded random survivable scenarios, run and counted")
    fuzz.add_argument("n", type=int, metavar="N")
    fuzz.add_argument("--seed", type=int, default=0)
    fuzz.add_argument("--out", default="runs/fuzz")
    fuzz.add_argument("--workers", type=int, default=None,
                      help="embedded Dask cluster's worker processes (default: one per core)")
    fuzz.add_argument("--scheduler", default=None, metavar="ADDRESS",
                      help="a running Dask scheduler, tcp://HOST:PORT")
    fuzz.add_argument("--duration", type=float, default=30.0, help="simulated seconds each")
    fuzz.add_argument("--planner", action="append",
                      help="repeat for several (default: all)")
    fuzz.add_argument("--controller", action="append", choices=list(CONTROLLERS),
                      help="repeat for several (default: all)")
    fuzz.add_argument("--vehicle", default="twotrack-fmu")
    fuzz.set_defaults(func=cmd_fuzz)

    fmu = sub.add_parser("fmu", help="build or check an FMU")
    fmu_sub = fmu.add_subparsers(dest="fmu_command", required=True, parser_class=_Parser)
    build = fmu_sub.add_parser("build", help="build the bundled two-track FMU")
    build.add_argument("--force", action="store_true")
    planner_fmu = fmu_sub.add_parser(
        "build-planner", help="build a planner with the testbench's driver as an FMU")
    planner_fmu.add_argument("--planner", default="proposed",
                             help="a registered planner or package.module:Factory")
    planner_fmu.add_argument("--planner-profile", default=None, metavar="NAME|PATH",
                             help="the default of the FMU's planner_profile parameter")
    planner_fmu.add_argument("--controller", default="stanley", choices=list(CONTROLLERS))
    planner_fmu.add_argument("--max-targets", type=_positive(int), default=32)
    planner_fmu.add_argument("--path-points", type=_positive(int), default=20)
    planner_fmu.add_argument("--out", type=Path, default=None)
    planner_fmu.add_argument("--force", action="store_true")
    traffic = fmu_sub.add_parser("build-traffic", help="build a scenario's traffic FMU")
    traffic.add_argument("scenario")
    traffic.add_argument("--traffic", choices=TRAFFIC_MODES, default=None)
    traffic.add_argument("--max-targets", type=int, default=32)
    traffic.add_argument("--out", type=Path, default=None)
    traffic.add_argument("--force", action="store_true")
    check = fmu_sub.add_parser("check", help="check an FMU against the vehicle interface")
    check.add_argument("fmu")
    check.add_argument("--fmu-map", type=Path, default=None)
    check.add_argument("--role", choices=["vehicle", "planner"], default="vehicle",
                       help="check the FMU as the vehicle, or as its counterpart (a planner "
                            "FMU: the vehicle's outputs in, its inputs out); default vehicle")
    fmu.set_defaults(func=cmd_fmu)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``testbench`` console script."""
    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args))
    except (ValueError, FileNotFoundError) as exc:
        # ScenarioError, RunFolderError, UsageError, a bad vehicle kind or mapping file
        sys.stderr.write(f"testbench: {exc}\n")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        sys.stderr.write("testbench: interrupted\n")
        return EXIT_RUN_FAILED


if __name__ == "__main__":
    sys.exit(main())
