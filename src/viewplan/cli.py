"""Command line: ``viewplan demo | plan | evaluate | methods | schema | export``.

Thin wiring only: parse, load the scene, run the search
(:func:`viewplan.planner.run_search`) or the evaluator, print a summary, write the
outputs. Streams: the result (the summary, or JSON with ``--json``) goes to stdout;
diagnostics (progress, "wrote ...", warnings, errors) go to stderr, and ``--quiet``
keeps only warnings and errors. Every error a user can cause ends as one line on
stderr and exit status 2 (130 for Ctrl-C before any result or while writing the
outputs). ``plan`` that finds no feasible view exits with status 3
(:data:`EXIT_INFEASIBLE`) after reporting the least bad one and why it fails.
``batch`` stopped by Ctrl-C (or SIGTERM) exits with 130 after one line on stderr; the
folders of the plans that finished are whole and the summary lists just those.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys

from viewplan import __version__
from viewplan.errors import ViewplanError

EXIT_USAGE = 2
#: ``plan`` found no feasible view (the least bad one is still reported and written).
EXIT_INFEASIBLE = 3
EXIT_INTERRUPTED = 130


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump), still exit status 2."""

    def error(self, message: str):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def _number_type(convert, accept, wanted: str):
    """An argparse ``type=``: ``convert`` the text, refuse values ``accept`` rejects."""

    def parse(text: str):
        try:
            value = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {wanted}, got {text!r}") from None
        if not accept(value):
            raise argparse.ArgumentTypeError(f"must be {wanted}, got {text}")
        return value

    return parse


_positive_int = _number_type(int, lambda value: value >= 1, "a positive integer")
_fraction = _number_type(float, lambda value: 0 < value <= 1, "a fraction in (0, 1]")
_nonnegative_int = _number_type(int, lambda value: value >= 0, "a non-negative integer")
_positive_float = _number_type(
    float, lambda value: value > 0 and math.isfinite(value), "a positive number"
)
_finite_float = _number_type(float, math.isfinite, "a finite number")
# Positions within the scene format's coordinate bound (MAX_COORDINATE, m).
_coordinate = _number_type(
    float,
    lambda value: math.isfinite(value) and abs(value) <= 1.0e4,
    "a finite number within +-10000 (m)",
)
_nonnegative_float = _number_type(
    float, lambda value: value >= 0 and math.isfinite(value), "a number >= 0"
)


def _registered(lookup):
    """An argparse ``type=``: a name ``lookup`` knows (its own error names the known ones)."""

    def parse(text: str) -> str:
        try:
            lookup(text)
        except ViewplanError as error:
            raise argparse.ArgumentTypeError(str(error)) from None
        return text

    return parse


def _method_name(text: str) -> str:
    from viewplan.optimize import get_method

    return _registered(get_method)(text)


def _space_name(text: str) -> str:
    from viewplan.spaces import get_space

    return _registered(get_space)(text)


def _scene_default(key: str, default) -> str:
    return f"default: the scene's search.{key}, else {default}"


def _add_search_settings(parser: argparse.ArgumentParser) -> None:
    """--method, --space, --max-evals, --time-limit, --seed, --target, --gain-tol."""
    from viewplan.settings import DEFAULT_MAX_EVALS, DEFAULT_METHOD, DEFAULT_SEED, DEFAULT_SPACE

    parser.add_argument(
        "--method",
        type=_method_name,
        help="search driver (see `viewplan methods`; "
        + _scene_default("method", DEFAULT_METHOD)
        + ")",
    )
    parser.add_argument(
        "--space",
        type=_space_name,
        help="search space: upright (3D look-at), pose (6D) or joints ("
        + _scene_default("space", DEFAULT_SPACE)
        + ")",
    )
    parser.add_argument(
        "--max-evals",
        type=_positive_int,
        metavar="N",
        help="evaluation budget (" + _scene_default("max_evals", DEFAULT_MAX_EVALS) + ")",
    )
    parser.add_argument(
        "--time-limit",
        type=_positive_float,
        default=None,
        metavar="S",
        help="stop the search after S seconds",
    )
    parser.add_argument(
        "--seed",
        type=_nonnegative_int,
        help="random seed (" + _scene_default("seed", DEFAULT_SEED) + ")",
    )
    parser.add_argument(
        "--target",
        type=_finite_float,
        metavar="BADNESS",
        help="stop at the first view of badness <= BADNESS (good enough)",
    )
    parser.add_argument(
        "--gain-tol",
        type=_nonnegative_float,
        metavar="TOL",
        help="stop when the largest expected gain <= TOL x the badness scale "
        "(diminishing returns; probabilistic and tree drivers)",
    )


def _add_search_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--out",
        metavar="DIR",
        default=None,
        help="write result.json, predicted.png, scene.png, convergence.png here "
        "(a view set: result.json, view1.png ..., coverage.png)",
    )
    parser.add_argument(
        "--views",
        type=_positive_int,
        metavar="K",
        help="plan a set of K views that serve the tasks between them (greedy, then "
        "refined jointly; --max-evals is per view)",
    )
    parser.add_argument(
        "--coverage",
        type=_fraction,
        metavar="F",
        help="plan as few views as cover the fraction F of a mesh task's surface",
    )
    _add_search_settings(parser)
    parser.add_argument(
        "--batch",
        type=_positive_int,
        default=1,
        metavar="K",
        help="points asked of the driver and evaluated together (default 1, the paper's "
        "one at a time; the plan depends on it)",
    )
    parser.add_argument(
        "--workers",
        type=_positive_int,
        default=1,
        metavar="N",
        help="processes evaluating each batch (default 1; the plan does not depend on "
        "it; workers share chunks of 4 points: give --batch K >= 4N)",
    )
    parser.add_argument(
        "--require-path",
        action="store_true",
        help="keep only views a collision-free joint path (OMPL) reaches from the camera "
        "robot's current joints; the path goes into result.json and scene.png",
    )
    parser.add_argument(
        "--html",
        action="store_true",
        help="also write report.html in --out: one self-contained page with an orbitable "
        "3-D view and the pictures embedded",
    )
    _add_stream_options(parser, "print result.json to stdout instead of the summary")


def _add_stream_options(parser: argparse.ArgumentParser, json_help: str) -> None:
    parser.add_argument("--json", action="store_true", help=json_help)
    parser.add_argument(
        "--quiet", action="store_true", help="no progress bar or 'wrote' lines on stderr"
    )


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="viewplan",
        description="Automatic camera placement for robot vision tasks "
        "(after Triggs & Laugier, ICRA 1995).",
    )
    parser.add_argument("--version", action="version", version=f"viewplan {__version__}")
    commands = parser.add_subparsers(
        dest="command", required=True, metavar="COMMAND", parser_class=_Parser
    )

    demo = commands.add_parser(
        "demo",
        help="plan the built-in two-robot workcell (Fig. 1)",
        description="Plan a camera pose for the built-in demo workcell.",
    )
    _add_search_options(demo)
    demo.set_defaults(run=_run_plan, scene=None)

    plan = commands.add_parser(
        "plan",
        help="plan a camera pose for a scene file",
        description="Plan a camera pose for SCENE (YAML).",
    )
    plan.add_argument("scene", metavar="SCENE", help="scene YAML file, or - for stdin")
    _add_search_options(plan)
    plan.set_defaults(run=_run_plan)

    evaluate = commands.add_parser(
        "evaluate",
        help="evaluate one camera position",
        description="Evaluate the camera at X Y Z looking at the task origin (or --look-at).",
    )
    evaluate.add_argument("scene", metavar="SCENE", help="scene YAML file, 'demo', or - for stdin")
    evaluate.add_argument(
        "--camera",
        nargs=3,
        type=_coordinate,
        required=True,
        metavar=("X", "Y", "Z"),
        help="camera position (m, world)",
    )
    evaluate.add_argument(
        "--look-at",
        nargs=3,
        type=_coordinate,
        default=None,
        metavar=("X", "Y", "Z"),
        help="aim point (default: task origin)",
    )
    evaluate.add_argument(
        "--task", metavar="NAME", help="of several tasks, the one to evaluate (default: the first)"
    )
    evaluate.add_argument(
        "--out",
        metavar="DIR",
        default=None,
        help="write evaluation.json, predicted.png, scene.png here",
    )
    _add_stream_options(evaluate, "print the evaluation as JSON")
    evaluate.set_defaults(run=_run_evaluate)

    methods = commands.add_parser(
        "methods",
        help="list search drivers and spaces",
        description="List search drivers and search spaces.",
    )
    methods.set_defaults(run=_run_methods)

    schema = commands.add_parser(
        "schema",
        help="print the scene file JSON schema",
        description="Print the JSON schema of scene files.",
    )
    schema.set_defaults(run=_run_schema)

    export = commands.add_parser(
        "export",
        help="write a plan's result.json as ROS or MoveIt YAML",
        description="Export RESULT (a plan's result.json) for the robot: --format ros gives "
        "a sensor_msgs/JointState, the camera's geometry_msgs/PoseStamped in the world and "
        "the REP-103 camera static transforms; --format moveit a joint-space goal.",
    )
    export.add_argument("result", metavar="RESULT", help="result.json written by plan --out")
    export.add_argument("--format", choices=("ros", "moveit"), required=True)
    export.add_argument(
        "--out", metavar="FILE", default=None, help="write the YAML here (default: stdout)"
    )
    export.set_defaults(run=_run_export)

    batch = commands.add_parser(
        "batch",
        help="plan many scenes, or one scene for many task poses",
        description="Plan every SCENE (YAML files, folders of them, or text lists of scene "
        "paths), or with --task-poses one SCENE for each task pose; one result per plan and "
        "a summary table (name, feasible, badness, evaluations, seconds, reason). A failing "
        "scene is a row with its reason; the others go on. Ctrl-C stops the batch with exit "
        "status 130, keeping the folders of the plans that finished and their summary.",
    )
    batch.add_argument("scenes", nargs="+", metavar="SCENE", help="scene file, folder or list")
    batch.add_argument(
        "--task-poses",
        metavar="FILE",
        help="YAML list of task poses ({xyz, rpy} or {matrix}, optional name): plan the one "
        "SCENE once per pose",
    )
    batch.add_argument(
        "--out",
        metavar="DIR",
        help="write DIR/<name>/ per plan (result.json and the three pictures, each folder "
        "whole as its plan finishes) and DIR/summary.csv, DIR/summary.json",
    )
    batch.add_argument(
        "--no-pictures",
        action="store_true",
        help="write only result.json per plan (no predicted/scene/convergence .png)",
    )
    batch.add_argument(
        "--workers",
        type=_positive_int,
        metavar="N",
        help="local processes (default: one per CPU, at most one per plan)",
    )
    batch.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the plans on a Dask cluster (e.g. tcp://host:8786) instead of locally",
    )
    _add_search_settings(batch)
    _add_stream_options(batch, "print the summary as JSON instead of a table")
    batch.set_defaults(run=_run_batch)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status (also for --help and usage errors)."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exit_:
        return int(exit_.code or 0)
    try:
        return args.run(args)
    except ViewplanError as error:
        return _fail(str(error))
    except BrokenPipeError:
        # stdout closed early (e.g. piped into `head`): stop quietly, as Unix tools do.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except OSError as error:
        where = error.filename or getattr(args, "out", None) or ""
        return _fail(f"{where}: {error.strerror or error}")
    except KeyboardInterrupt:
        print("viewplan: interrupted before any result", file=sys.stderr)
        return EXIT_INTERRUPTED


def _fail(message: str) -> int:
    print(f"viewplan: error: {' '.join(message.split())}", file=sys.stderr)
    return EXIT_USAGE


#: Bytes of scene YAML read from stdin at most.
STDIN_LIMIT = 16 * 2**20


def _load(path: str | None):
    import viewplan

    if path is None or path == "demo":
        return viewplan.demo_scene()
    if path == "-":
        from viewplan.scene.io import scene_from_text

        data = sys.stdin.buffer.read(STDIN_LIMIT + 1)
        if len(data) > STDIN_LIMIT:
            raise ViewplanError(f"<stdin>: more than {STDIN_LIMIT} bytes of scene YAML")
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as error:
            raise ViewplanError(f"<stdin>: not UTF-8 text ({error.reason})") from None
        return scene_from_text(text, file="<stdin>")
    return viewplan.load_scene(path)


def _result_out(text: str) -> None:
    """Print the result on stdout; if the reader has gone (``| head``), drop the rest
    of stdout quietly, so the command still writes its --out files and exits as usual."""
    try:
        print(text, flush=True)
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


def _note(args, message: str) -> None:
    """A diagnostic line on stderr, unless ``--quiet``."""
    if not args.quiet:
        print(message, file=sys.stderr)


def _run_plan(args) -> int:
    from viewplan.planner import resolve_search, run_search
    from viewplan.render.outputs import check_out, write_plan

    scene = _load(args.scene)
    if args.out is not None:
        check_out(args.out)  # refuse '' and / before the search, not after it
    if args.views is not None or args.coverage is not None or len(scene.task_list()) > 1:
        return _run_view_set(args, scene)
    # Flags left out are None: the scene's search section, else the defaults, decide.
    flags = dict(method=args.method, space=args.space, max_evals=args.max_evals, seed=args.seed)
    flags.update(target=args.target, gain_tol=args.gain_tol)
    choice = resolve_search(scene, **flags)
    progress = None
    if sys.stderr.isatty() and not args.quiet:
        from viewplan.progress import SearchProgress

        progress = SearchProgress(choice.max_evals)
    try:
        result = run_search(
            scene,
            choice,
            time_limit=args.time_limit,
            callback=progress,
            require_path=args.require_path,
            batch=args.batch,
            workers=args.workers,
        )
    finally:
        if progress is not None:
            progress.close()
    _result_out(result.to_json() if args.json else format_plan(result))
    if args.out is not None:
        try:
            written = write_plan(result, scene, args.out, html=args.html)
        except KeyboardInterrupt:
            print(f"viewplan: interrupted writing {args.out}; left as it was", file=sys.stderr)
            return EXIT_INTERRUPTED
        _note(args, "wrote " + ", ".join(str(path) for path in written))
    if result.interrupted:
        print("viewplan: search interrupted; reported the best pose found", file=sys.stderr)
    if not result.feasible:
        print(
            f"viewplan: warning: no feasible pose found; reported the least bad "
            f"({_why(result.evaluation)})",
            file=sys.stderr,
        )
        return EXIT_INFEASIBLE
    return 0


def _run_view_set(args, scene) -> int:
    """``plan`` for several tasks, ``--views K`` or ``--coverage F``: a view set."""
    from viewplan.render.outputs import write_view_set
    from viewplan.view_sets import plan_views

    flags = dict(method=args.method, space=args.space, max_evals=args.max_evals, seed=args.seed)
    result = plan_views(
        scene, args.views, coverage=args.coverage, time_limit=args.time_limit, **flags
    )
    _result_out(result.to_json() if args.json else result.summary())
    if args.out is not None:
        try:
            written = write_view_set(result, scene, args.out)
        except KeyboardInterrupt:
            print(f"viewplan: interrupted writing {args.out}; left as it was", file=sys.stderr)
            return EXIT_INTERRUPTED
        _note(args, "wrote " + ", ".join(str(path) for path in written))
    if not result.feasible:
        print("viewplan: warning: some view is infeasible; reported the least bad", file=sys.stderr)
    return 0


def _run_export(args) -> int:
    from pathlib import Path

    from viewplan.export import export_text

    text = export_text(args.result, args.format)
    if args.out is None:
        sys.stdout.write(text)
    else:
        Path(args.out).write_text(text)
        print(f"wrote {args.out}", file=sys.stderr)
    return 0


def _run_evaluate(args) -> int:
    import numpy as np

    from viewplan.evaluation.evaluator import Evaluator
    from viewplan.geometry.transforms import look_at
    from viewplan.render.outputs import write_evaluation
    from viewplan.spaces import task_origin

    scene = _load(args.scene)
    names = scene.task_names()
    if args.task is not None and args.task not in names:
        return _fail(f"unknown task {args.task!r}; the scene's tasks: {', '.join(names)}")
    scene = scene.for_task(0 if args.task is None else names.index(args.task))
    target = task_origin(scene) if args.look_at is None else np.array(args.look_at)
    cam2world = look_at(np.array(args.camera), target)
    evaluator = Evaluator(scene)
    evaluation = evaluator.evaluate(cam2world, full=True)
    if args.json:
        _result_out(json.dumps(evaluation.to_dict(), indent=2, default=float))
    else:
        _result_out(format_evaluation(evaluation))
    if args.out is not None:
        written = write_evaluation(evaluation, scene, args.out, robots=evaluator.workcell.robots)
        _note(args, "wrote " + ", ".join(str(path) for path in written))
    return 0


def _run_batch(args) -> int:
    """``batch``: each finished plan's folder is written whole as it finishes; the
    summary files last (or, after Ctrl-C, for the plans that finished)."""
    import time

    from viewplan import batch
    from viewplan.interrupts import deferred_interrupts, raise_if_interrupted
    from viewplan.render.outputs import check_out, write_files

    out = None if args.out is None else check_out(args.out)
    if args.task_poses is not None:
        if len(args.scenes) != 1:
            raise ViewplanError("--task-poses takes exactly one SCENE")
        jobs = batch.task_pose_jobs(_load(args.scenes[0]), args.task_poses)
    else:
        jobs = batch.scene_jobs(args.scenes)
    options = dict(method=args.method, space=args.space, max_evals=args.max_evals)
    options.update(seed=args.seed, time_limit=args.time_limit)
    options.update(target=args.target, gain_tol=args.gain_tol)
    workers = args.workers or max(1, min(os.cpu_count() or 1, len(jobs)))
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    finished: dict[str, dict] = {}
    counts = {"written": 0, "failed": 0}
    progress = None
    if sys.stderr.isatty() and not args.quiet:
        from viewplan.progress import ProgressBar

        progress = ProgressBar(len(jobs), "plans", "plans/min")
    start = time.perf_counter()

    def done(row, files) -> None:
        with deferred_interrupts():  # a plan's folder and its row go in together
            if out is not None and files is not None:
                write_files(files, out / row["name"])
                counts["written"] += 1
            finished[row["name"]] = row
        counts["failed"] += not row["feasible"]
        if progress is not None:
            seconds = time.perf_counter() - start
            progress.update(len(finished), seconds, f"{counts['failed']} failed")
        raise_if_interrupted()  # one a library swallowed stops the batch here

    try:
        rows = batch.run_batch(
            jobs,
            options,
            workers=workers,
            scheduler=args.scheduler,
            pictures=not args.no_pictures,
            on_done=done,
        )
    except KeyboardInterrupt:
        rows = [finished[job.name] for job in jobs if job.name in finished]
        if out is not None:
            _write_summary(out, rows)
        _result_out(batch.summary_json(rows) if args.json else format_summary(rows))
        where = "" if out is None else f" (their folders and summary in {out})"
        print(
            f"viewplan: batch interrupted; {len(rows)} of {len(jobs)} plans finished{where}",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    finally:
        if progress is not None:
            progress.close()
    _result_out(batch.summary_json(rows) if args.json else format_summary(rows))
    if out is not None:
        _write_summary(out, rows)
        plans = counts["written"]
        _note(args, f"wrote {out / 'summary.csv'}, {out / 'summary.json'} and {plans} plan folders")
    return 0


def _write_summary(out, rows) -> None:
    """summary.csv and summary.json in ``out``, each replaced whole (temp file, rename)."""
    from viewplan import batch
    from viewplan.interrupts import deferred_interrupts

    for name, text in (
        ("summary.csv", batch.summary_csv(rows)),
        ("summary.json", batch.summary_json(rows) + "\n"),
    ):
        staged = out / f".{name}.viewplan-{os.getpid()}"
        with deferred_interrupts():  # no temp file is left behind
            staged.write_text(text)
            os.replace(staged, out / name)


def format_summary(rows) -> str:
    """The batch summary as a text table, one row per plan."""
    lines = [f"{'name':<20} {'feasible':<8} {'badness':>10} {'evals':>6} {'seconds':>8}  reason"]
    for row in rows:
        badness = "-" if row["badness"] is None else f"{row['badness']:.4g}"
        lines.append(
            f"{row['name']:<20} {'yes' if row['feasible'] else 'NO':<8} {badness:>10} "
            f"{row['evaluations']:>6} {row['seconds']:>8.2f}  {row['reason'] or ''}"
        )
    feasible = sum(1 for row in rows if row["feasible"])
    lines.append(f"{feasible} of {len(rows)} plans feasible")
    return "\n".join(lines)


def _run_methods(args) -> int:
    # the catalogue reads the built-in classes' source: no numpy, no back-end imported
    from viewplan.catalogue import builtin_drivers, builtin_spaces, driver_summary

    print("search drivers (--method):")
    for name in builtin_drivers():
        print(f"  {name:<16} {driver_summary(name)}")
    print("search spaces (--space):")
    for name, summary in builtin_spaces().items():
        print(f"  {name:<16} {summary}")
    return 0


def _run_schema(args) -> int:
    from viewplan.scene.io import scene_schema

    print(json.dumps(scene_schema(), indent=2))
    return 0


def _why(evaluation) -> str:
    from viewplan.evaluation.why import infeasible_reason

    return infeasible_reason(evaluation) or "feasible"


def format_plan(result) -> str:
    """Terminal summary of a :class:`viewplan.planner.Plan`."""
    position = result.cam2world[:3, 3]
    axis = result.cam2world[:3, 2]
    lines = [
        f"scene {result.scene_name!r}: {result.method} search in the {result.space} space, "
        f"seed {result.seed}",
        f"{result.evaluations} evaluations in {result.seconds:.2f} s, stop: {result.stop} "
        f"({result.message})",
        f"camera position  {_vector(position)} m",
        f"optical axis     {_vector(axis)}",
        "joints (rad)     " + ("unreachable" if result.joints is None else _vector(result.joints)),
        *_path_lines(result),
        f"feasible {'yes' if result.feasible else 'NO (' + _why(result.evaluation) + ')'}, "
        f"badness {result.badness:.4g}, "
        f"worst occluder {result.worst_occluder or 'none'}",
        _breakdown_table(result.breakdown),
    ]
    return "\n".join(lines)


def _path_lines(result) -> list[str]:
    path = getattr(result, "path", None)
    if path is None:
        return []
    return [
        f"joint path       {len(path.waypoints)} waypoints, {path.length:.3f} rad, "
        f"{path.planner} in {path.seconds:.2f} s, clearance {path.clearance * 1000:.0f} mm"
    ]


def format_evaluation(evaluation) -> str:
    """Terminal summary of one ``Evaluation``."""
    lines = [
        f"camera position  {_vector(evaluation.cam2world[:3, 3])} m",
        "joints (rad)     "
        + ("unreachable" if evaluation.joints is None else _vector(evaluation.joints)),
        f"feasible {'yes' if evaluation.feasible else 'NO (' + _why(evaluation) + ')'}, "
        f"badness {evaluation.badness:.4g}"
        + (f", discarded at {evaluation.discarded_at}" if evaluation.discarded_at else "")
        + f", worst occluder {evaluation.worst_occluder or 'none'}",
        _breakdown_table(evaluation.breakdown),
    ]
    return "\n".join(lines)


def _vector(values) -> str:
    return "(" + ", ".join(f"{float(v):+.3f}" for v in values) + ")"


def _breakdown_table(breakdown: dict[str, float]) -> str:
    rows = ["test          weighted badness"]
    rows += [f"  {name:<12} {value:>12.4g}" for name, value in breakdown.items()]
    rows.append(f"  {'total':<12} {sum(breakdown.values()):>12.4g}")
    return "\n".join(rows)
