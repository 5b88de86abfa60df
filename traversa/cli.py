"""The ``traversa`` command line: thin wrappers over the functions the notebooks call.

Every expected failure (bad params, scene or dataset) ends with one line on stderr naming
the problem and exit status 2; nothing is half-written.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from traversa.config import ConfigError, load_params
from traversa.errors import TraversaError, shorten
from traversa.storage import atomic

EXIT_USAGE = 2
#: A shell's status for a command ended by SIGPIPE (``traversa predict ... | head -1``).
EXIT_BROKEN_PIPE = 128 + 13
#: Characters of an error message: every echoed value is capped, this caps the rest.
MAX_MESSAGE = 500
PARAMS_HELP = "parameter file (default: ./params.yaml; without one, an error)"


def _params(path: str | None, scheduler: str | None = None):
    """The given params file, else ./params.yaml; there are no built-in defaults, so a
    missing file is an error, never a silent fallback. ``scheduler`` (``--scheduler``)
    replaces ``engine.scheduler``."""
    if path is None and not Path("params.yaml").exists():
        raise ConfigError(f"no --params given and no params.yaml in {Path.cwd()}")
    params = load_params(path or "params.yaml")
    if scheduler is None:
        return params
    import dataclasses

    from traversa.config import EngineParams, is_scheduler_address

    if not is_scheduler_address(scheduler):
        raise ConfigError(f"--scheduler {scheduler!r}: expected tcp://HOST:PORT")
    return dataclasses.replace(params, engine=EngineParams(scheduler=scheduler))


def _params_path(args) -> str:
    return args.params or "params.yaml"


def _cmd_generate(args) -> int:
    params = _params(args.params, args.scheduler)
    flag, out = "--out", args.out
    if out is None:
        flag = f"{args.section}.out_dir"
        out = getattr(params, args.section).out_dir
    atomic.check_folder(out, flag)
    atomic.refuse_inputs([(flag, out)], [_params_path(args)])
    with atomic.folder_lock(out):
        if args.section == "generalization":
            return _generate_generalization(params, args)
        if args.section == "experience":
            return _generate_experience(params, args)
        from traversa.experiments.episodes import generate  # after the checks: Bullet is slow

        meta = generate(params, out_dir=args.out, workers=args.workers, progress=not args.quiet)
    print(f"{meta['n_episodes']} episodes, {meta['n_features']} features each")
    print("afforded share per action:")
    for name, share in meta["afforded_share"].items():
        print(f"  {name:<10} {share:6.1%}")
    return 0


def _generate_generalization(params, args) -> int:
    """Table I's datasets: one object ahead, one action, one dataset per shape."""
    import dataclasses

    from traversa.experiments import single_object

    if args.out is not None:
        g = dataclasses.replace(params.generalization, out_dir=args.out)
        params = dataclasses.replace(params, generalization=g)
    metas = single_object.generate_all(params, workers=args.workers, progress=not args.quiet)
    action = params.generalization.action
    print(f"{action} action, one object ahead; afforded share per shape:")
    for shape, meta in metas.items():
        share = meta["afforded_share"][action]
        print(f"  {shape:<17} {meta['n_episodes']:>5} episodes {share:6.1%}")
    print(f"written to {params.generalization.out_dir}/")
    return 0


def _generate_experience(params, args) -> int:
    """The robot's own experience: walks through training rooms, every state labeled."""
    from traversa.experiments import experience
    from traversa.experiments.episodes import generate  # after the checks: importing Bullet is slow

    walk_params = experience.experience_params(params)
    meta = generate(
        walk_params,
        out_dir=args.out,
        workers=args.workers,
        progress=not args.quiet,
        sampler=experience.walks_of(params),
        desc="walk states",
    )
    e = params.experience
    print(f"{e.n_rooms} walks of {e.steps_per_room} states ({e.policy} moves), every action tried")
    print("afforded share per action:")
    for name, share in meta["afforded_share"].items():
        print(f"  {name:<10} {share:6.1%}")
    print(f"written to {args.out or e.out_dir}/")
    return 0


def _cmd_scene_run(args) -> int:
    from traversa.world.scene import load_scene

    params = _params(args.params)
    if args.record:
        atomic.check_file(args.record, "--record")
        atomic.refuse_inputs([("--record", args.record)], [args.scene, _params_path(args)])
    objects = load_scene(args.scene)
    from traversa.experiments.scene_run import run_scene  # after the checks: Bullet is slow

    result = run_scene(params, objects, record_path=args.record, where=args.scene)
    if args.json:
        print(json.dumps({"actions": result}, indent=2))
    else:
        print(f"{'action':<10} {'heading':>8} {'outcome':<13} {'moved':>7} {'expected':>8}")
        for row in result:
            outcome = "afforded" if row["success"] else "stopped"
            print(
                f"{row['name']:<10} {row['heading_deg']:>7.0f}° {outcome:<13} "
                f"{row['displacement_m']:>6.2f}m {row['expected_m']:>7.2f}m"
            )
    if args.record:
        print(f"recording written to {args.record}", file=sys.stderr)
    return 0


def _cmd_learn(args) -> int:
    params = _params(args.params)
    flag = f"{args.section}.models_path"
    models_path = getattr(params, args.section).models_path
    _check_timings(args)
    atomic.check_file(models_path, flag)
    atomic.refuse_inputs(
        [(flag, models_path), ("--timings", args.timings)],
        [_params_path(args), args.data or params.episodes.out_dir],
    )
    from traversa.learning import models, protocol_files, training  # after the checks: slow
    from traversa.storage import dataset

    data = dataset.load_dataset(args.data or params.episodes.out_dir, params)
    if args.section == "experience":
        out, result, fingerprint = _learn_experience(params, data)
    else:
        out = Path(params.learning.models_path)
        result = training.run_protocol(
            data.features,
            data.labels,
            data.actions,
            params.learning,
            seed=params.learning.split_seed,
        )
        fingerprint = models.params_fingerprint(params)
    model_set = result.model_set(data.meta["headings_deg"], fingerprint)
    models.save_models(out, model_set)
    protocol_files.save_protocol(result, out.parent)
    timings = result.timings()
    if args.timings:
        _write_timings(args.timings, timings)
    summary = result.summary()
    print(
        f"learned {len(summary)} actions in {timings['total_s']:.1f} s"
        f" (ReliefF {timings['relieff_s']:.1f} s)"
    )
    print(f"{'action':<10} {'features':>8} {'share':>7} {'test accuracy':>14}")
    for row in summary.itertuples():
        print(
            f"{row.action:<10} {row.n_selected:>8} {row.share_selected:>7.2%} {row.test_accuracy:>14.1%}"
        )
    print(f"models written to {out}")
    return 0


def _learn_experience(params, data):
    """The wandering robot's models: the scenes' episodes and its own walks' states."""
    from traversa.experiments import experience

    walks = experience.load_walks(params)
    result = experience.learn_with_experience(data, walks, params)
    print(f"{len(data.features)} episodes and {len(walks.features)} walk states")
    return Path(params.experience.models_path), result, experience.models_fingerprint(params)


def _check_timings(args) -> None:
    """A --timings path is tried before the run: found after it, it would lose the times."""
    if args.timings:
        atomic.check_file(args.timings, "--timings")
        atomic.refuse_inputs([("--timings", args.timings)], [_params_path(args)])


def _write_timings(path: str, timings: dict) -> None:
    """A stage's measured seconds, apart from its results: the results then hash the same
    on every re-run, and DVC keeps the stages that read them."""
    from traversa.storage.atomic import atomic_write

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, lambda tmp: tmp.write_text(json.dumps(timings, indent=2) + "\n"))


def _cmd_sweep(args) -> int:
    params = _params(args.params, args.scheduler)
    atomic.check_folder(params.scene_sweep.out_dir, "scene_sweep.out_dir")
    from traversa.experiments import sweep

    results = sweep.run_sweep(params, workers=args.workers, progress=not args.quiet)
    table = sweep.summary(results)
    print(f"{'reach':>6} {'afforded':>9} {'majority':>9} {'accuracy':>9} {'balanced':>9}")
    for row in table.itertuples():
        print(
            f"{row.distance_max_m:>5.2f}m {row.afforded_share:>9.1%} {row.majority_accuracy:>9.1%}"
            f" {row.test_accuracy:>9.1%} {row.balanced_accuracy:>9.1%}"
        )
    print(f"results written to {Path(params.scene_sweep.out_dir) / 'results.csv'}")
    return 0


def _cmd_study(args) -> int:
    """The perception study: normal estimator x training noise, side by side."""
    import dataclasses

    params = _params(args.params, args.scheduler)
    _check_timings(args)
    atomic.check_folder(params.perception_study.out_dir, "perception_study.out_dir")
    if args.workers is not None:
        study = dataclasses.replace(params.perception_study, workers=args.workers)
        params = dataclasses.replace(params, perception_study=study)
    from traversa.experiments import perception_study
    from traversa.storage import dataset

    data = dataset.load_dataset(params.episodes.out_dir, params)
    results = perception_study.run_study(params, data, progress=not args.quiet)
    shares = perception_study.read_variants(params)
    if args.timings:
        _write_timings(args.timings, perception_study.feature_times(results))
    table = perception_study.summary(results, shares)
    print(
        f"{'variant':<14} {'noise':>6} {'test':>6} {'worst':>6} {'bal.':>6}"
        f" {'fig6 real':>9} {'office':>7} {'floor':>6} {'ms':>5}"
    )
    for row in table.itertuples():
        print(
            f"{row.variant:<14} {row.train_noise_m * 1000:>4.0f}mm {row.test_accuracy:>6.1%}"
            f" {row.worst_test_accuracy:>6.1%} {row.balanced_accuracy:>6.1%}"
            f" {row.fig6_reality_accuracy:>9.1%} {row.office_reality_accuracy:>7.1%}"
            f" {row.floor_bin_share_1cm:>6.1%} {row.feature_ms:>5.1f}"
        )
    print(f"results written to {params.perception_study.out_dir}/")
    return 0


def _cmd_missing(args) -> int:
    """The missing-data study: lost echoes, sparse clouds, a camera's view, side by side."""
    params = _params(args.params, args.scheduler)
    from traversa.experiments import missing_data
    from traversa.storage import dataset
    from traversa.storage.atomic import atomic_write

    if args.workers is not None:
        params = missing_data.with_params(params, workers=args.workers)
    model_paths = {
        "paper": params.learning.models_path,
        "deployed": params.experience.models_path,
    }
    outputs = [("--table", args.table), ("--metrics", args.metrics), ("--timings", args.timings)]
    for flag, path in outputs:
        if path:
            atomic.check_file(path, flag)
    atomic.refuse_inputs(outputs, [_params_path(args), *model_paths.values()])
    data = dataset.load_dataset(params.episodes.out_dir, params)
    table, times = missing_data.run_study(params, data, model_paths, progress=not args.quiet)
    study = missing_data.metrics(table)
    for path, write in (
        (args.table, lambda tmp: table.to_csv(tmp, index=False, float_format="%.6g")),
        (args.metrics, lambda tmp: tmp.write_text(json.dumps(study, indent=2) + "\n")),
    ):
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        atomic_write(Path(path), write)
    if args.timings:
        _write_timings(args.timings, times)
    summary = missing_data.summary(table)
    print(f"{'models':<9} {'condition':<30} {'acc.':>6} {'bal.':>6} {'maj.':>6} {'unknown':>8}")
    for r in summary.itertuples():
        print(
            f"{r.models:<9} {r.condition:<30} {r.accuracy:>6.1%} {r.balanced_accuracy:>6.1%}"
            f" {r.majority_accuracy:>6.1%} {r.unknown_share:>8.1%}"
        )
    for models, entry in study["models"].items():
        for target, verdict in entry["verdicts"].items():
            print(f"{models}: {target}: {'holds' if verdict['holds'] else 'FAILS'}")
    return 0


def _cmd_wander_learn(args) -> int:
    """Learning while wandering: the three learners' curves in the evaluation rooms."""
    import dataclasses

    params = _params(args.params, args.scheduler)
    if args.workers is not None:
        section = dataclasses.replace(params.learning_while_wandering, workers=args.workers)
        params = dataclasses.replace(params, learning_while_wandering=section)
    outputs = [("--metrics", args.metrics), ("--table", args.table)]
    for flag, path in outputs:
        atomic.check_file(path, flag)
    atomic.refuse_inputs(outputs, [_params_path(args)])
    _check_timings(args)
    from traversa.experiments import learning_while_wandering as lww

    say = None if args.quiet else (lambda text: print(text, file=sys.stderr))
    m, seconds = lww.run_stage(params, ".", args.metrics, args.table, say)
    if args.timings:
        _write_timings(args.timings, seconds)
    for name in ("privileged", "one_outcome", "random_walks"):
        for p in m[name]["rounds" if name == "privileged" else "checkpoints"]:
            print(f"{name:<12} {p['labelled_states']:>5} labelled: {p['stops']:.1f} stops")
    print(f"oracle {m['oracle']['stops']:.1f} stops; deployed {m['deployed']['stops']:.1f} stops")
    final = m["final"]
    last = ", ".join(f"{name} {final[name]['stops']:.1f}" for name in ("privileged", "one_outcome"))
    print(f"in {final['rooms']} rooms: {last}; oracle {final['oracle']['stops']:.1f} stops")
    return 0


def _cmd_predict(args) -> int:
    import numpy as np

    from traversa.experiments.experience import models_fingerprint
    from traversa.experiments.predict_input import read_predict_input
    from traversa.learning import known
    from traversa.learning.models import load_models, params_fingerprint
    from traversa.perception import features
    from traversa.perception.clouds.levelling import ScannerPose

    params = _params(args.params)
    # The wandering robot's models by default (committed); the paper's, or any model file
    # learned with these parameters, on request.
    either = (models_fingerprint(params), params_fingerprint(params))
    models = load_models(args.models or params.experience.models_path, params, either)
    pose = None
    if any(v is not None for v in (args.scanner_height, args.scanner_pitch, args.scanner_roll)):
        pose = ScannerPose(
            height_m=params.robot.scanner_height_m
            if args.scanner_height is None
            else args.scanner_height,
            pitch_deg=args.scanner_pitch or 0.0,
            roll_deg=args.scanner_roll or 0.0,
        )
    given = read_predict_input(args.input, params, pose=pose, level=args.level)
    vector = features.compute_features(given.image, params.scanner, params.features)
    per_grid = features.feature_layout(params.scanner, params.features).per_grid
    rows = [a.to_dict() for a in known.answers(models, vector, per_grid)]
    _report_cloud(args.input, given, fitted=args.level)
    unknown_share = float(np.isnan(given.image).mean())
    if args.json:
        out = {"actions": rows, "unknown_pixel_share": round(unknown_share, 6)}
        if given.coverage is not None:
            out["coverage"] = given.coverage.to_dict()
        if given.pose is not None:
            out["pose"] = {**given.pose.to_dict(), "fitted": args.level}
        print(json.dumps(out, indent=2))
    else:
        print(f"{'action':<10} {'prediction':<14} {'SVM decision':>18} {'known':>6}")
        for row in rows:
            verdict = {True: "afforded", False: "not afforded", None: "cannot tell"}
            low, high = row["decision_bounds"]
            value = (
                f"{row['decision']:.3f}"
                if row["decision"] is not None
                else "-"
                if low is None
                else f"{low:.2f} .. {high:.2f}"
            )
            print(
                f"{row['name']:<10} {verdict[row['afforded']]:<14} {value:>18}"
                f" {row['known_share']:>6.0%}"
            )
    return 0


def _report_cloud(path, given, fitted: bool) -> None:
    """How a point cloud became the image, on stderr: the fitted pose, the coverage."""
    if given.pose is not None and fitted:
        p = given.pose
        print(
            f"{path}: levelled by the floor: scanner {p.height_m:.3f} m above it,"
            f" pitch {p.pitch_deg:+.2f} deg, roll {p.roll_deg:+.2f} deg",
            file=sys.stderr,
        )
    if given.coverage is not None:
        c = given.coverage
        print(
            f"{path}: {c.sampled_share:.1%} of pixels hold a point, {c.filled_share:.1%} after"
            f" filling gaps; {c.empty_pixels} pixels empty: unknown where the floor lies"
            " within range, misses above",
            file=sys.stderr,
        )


def _engine_options(parser: argparse.ArgumentParser, workers_default: str) -> None:
    """The options every stage on the engine takes: params, workers, scheduler, quiet."""
    parser.add_argument("--params", default=None, help=PARAMS_HELP)
    parser.add_argument(
        "--workers", type=int, default=None, help=f"processes (default: {workers_default})"
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="tcp://HOST:PORT",
        help="run the tasks on this dask scheduler's workers (default: engine.scheduler;"
        " null there: a LocalCluster of --workers processes)",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def _add_generate(sub) -> None:
    """``traversa generate``: the datasets of the three sections."""
    gen = sub.add_parser("generate", help="make the labeled episode dataset")
    _engine_options(gen, "the section's workers")
    gen.add_argument(
        "--section",
        choices=("episodes", "generalization", "experience"),
        default="episodes",
        help="episodes: the learning dataset (Sec. V-A); generalization: Table I's "
        "single-object datasets, one per shape (Sec. V-C); experience: the robot's walks "
        "through training rooms, every state labeled (README, Deviations)",
    )
    gen.add_argument("--out", default=None, help="output folder (default: the section's out_dir)")
    gen.set_defaults(func=_cmd_generate)


def _add_scene(sub) -> None:
    """``traversa scene run``: the seven actions in a scene file."""
    scene = sub.add_parser("scene", help="work with scene files")
    scene_sub = scene.add_subparsers(dest="scene_command", required=True)
    run = scene_sub.add_parser("run", help="run every action in a scene and print the outcomes")
    run.add_argument("scene", help="scene JSON file")
    run.add_argument(
        "--params",
        default=None,
        help=PARAMS_HELP,
    )
    run.add_argument("--record", default=None, help="write a rerun recording (.rrd)")
    run.add_argument("--json", action="store_true", help="print JSON")
    run.set_defaults(func=_cmd_scene_run)


def _add_learn(sub) -> None:
    """``traversa learn``: the paper's protocol, on the episodes or with the walks."""
    learn = sub.add_parser("learn", help="the paper's protocol: ReliefF, threshold, SVM per action")
    learn.add_argument("--params", default=None, help=PARAMS_HELP)
    learn.add_argument("--data", default=None, help="dataset folder (default: episodes.out_dir)")
    learn.add_argument(
        "--section",
        choices=("learning", "experience"),
        default="learning",
        help="learning: the paper's models, from the episodes (to learning.models_path); "
        "experience: from the episodes and the walks together (to experience.models_path)",
    )
    learn.add_argument(
        "--timings",
        default=None,
        metavar="PATH",
        help="write the measured seconds here as JSON (ReliefF, the protocol, each action's"
        " search and fit); the results hold none",
    )
    learn.set_defaults(func=_cmd_learn)


def _add_studies(sub) -> None:
    """The studies beyond one protocol: ``sweep``, ``study``, ``missing``, ``wander-learn``."""
    sweep = sub.add_parser(
        "sweep", help="the scenes' reach swept: a dataset and the protocol per distance_max_m"
    )
    _engine_options(sweep, "episodes.workers")
    sweep.set_defaults(func=_cmd_sweep)

    study = sub.add_parser(
        "study",
        help="the perception study: each normal estimator x training noise, learned on the"
        " same rescanned episodes and met in the reality profile",
    )
    _engine_options(study, "perception_study.workers")
    study.add_argument(
        "--timings",
        default=None,
        metavar="PATH",
        help="write the measured seconds here as JSON (milliseconds per image of each variant"
        " and noise); the results hold none",
    )
    study.set_defaults(func=_cmd_study)

    missing = sub.add_parser(
        "missing",
        help="the missing-data study: test scenes rescanned with lost echoes, as sparse"
        " clouds and through a camera's view, answered by the models or 'cannot tell'",
    )
    _engine_options(missing, "missing_data.workers")
    missing.add_argument(
        "--table",
        default="reports/tables/missing_data.csv",
        help="per model set, condition and action: the answers' counts (CSV)",
    )
    missing.add_argument(
        "--metrics",
        default="reports/metrics/missing_data.json",
        help="per model set and condition: the summary and the targets' verdicts (JSON)",
    )
    missing.add_argument(
        "--timings", default=None, metavar="PATH", help="feature milliseconds per image (JSON)"
    )
    missing.set_defaults(func=_cmd_missing)

    lww = sub.add_parser(
        "wander-learn", help="learning while wandering: rounds, one outcome, random walks"
    )
    _engine_options(lww, "learning_while_wandering.workers")
    lww.add_argument("--metrics", default="reports/metrics/learning_while_wandering.json")
    lww.add_argument("--table", default="reports/tables/learning_while_wandering.csv")
    lww.add_argument(
        "--timings", default=None, metavar="PATH", help="write the wall seconds per part here"
    )
    lww.set_defaults(func=_cmd_wander_learn)


def _add_predict(sub) -> None:
    """``traversa predict``: each action's answer for a scene, range image or cloud."""
    predict = sub.add_parser(
        "predict",
        help="predict each action's affordance from a scene, range image or point cloud",
        description="Per action: afforded or not, and the SVM decision value. A point cloud"
        " (.ply, .pcd ascii/binary/binary_compressed, uos .3d, or .npy N x 3) is moved into"
        " the model's scanner frame (level, the floor robot.scanner_height_m below) from"
        " --scanner-height/--scanner-pitch/--scanner-roll or, with --level, from the floor"
        " it sees; readings at zero or beyond max range and points on the robot's own body"
        " are dropped; it is projected into the range image (nearest point per pixel) and"
        " each pixel without a point between two points of one surface, one pixel away,"
        " gets their mean range; pixels still empty read as misses. The coverage (and a"
        " fitted pose) is printed on stderr and in --json.",
    )
    predict.add_argument(
        "input",
        help="scene .json, range image .npy (rows x cols, metres), or point cloud .ply, .pcd,"
        " .npy (N x 3, scanner frame: x forward, y left, z up, metres) or uos .3d (3DTK:"
        " x right, y up, z forward, centimetres)",
    )
    predict.add_argument("--params", default=None, help=PARAMS_HELP)
    predict.add_argument(
        "--models",
        default=None,
        help="model file (default: experience.models_path, the wandering robot's models,"
        " committed; learning.models_path holds the paper's)",
    )
    predict.add_argument(
        "--scanner-height",
        type=float,
        default=None,
        metavar="M",
        help="the cloud's scanner: optical centre's height above the floor, metres"
        " (default: robot.scanner_height_m)",
    )
    predict.add_argument(
        "--scanner-pitch",
        type=float,
        default=None,
        metavar="DEG",
        help="the cloud's scanner: pitch, degrees, + looks down (default: 0)",
    )
    predict.add_argument(
        "--scanner-roll",
        type=float,
        default=None,
        metavar="DEG",
        help="the cloud's scanner: roll, degrees, + tips its left end up (default: 0)",
    )
    predict.add_argument(
        "--level",
        action="store_true",
        help="fit the floor (RANSAC, then least squares) to find the cloud's scanner height"
        " and tilt; fails if no floor is in view",
    )
    predict.add_argument("--json", action="store_true", help="print JSON")
    predict.set_defaults(func=_cmd_predict)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="traversa", description="Learning traversability affordances (Ugur et al. 2007)."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    for add in (_add_generate, _add_scene, _add_learn, _add_studies, _add_predict):
        add(sub)
    return parser


def _discard_stdout() -> None:
    """The reader of our output is gone (``| head``): what is left to write, down to the
    interpreter's last flush, goes to /dev/null, so the exit is quiet (Python's recipe)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # not a real file (captured in tests): nothing to flush
        pass


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "workers", None) is not None and args.workers < 1:
        parser.error("--workers must be >= 1")
    if getattr(args, "level", False) and any(
        getattr(args, name) is not None
        for name in ("scanner_height", "scanner_pitch", "scanner_roll")
    ):
        parser.error("--level fits the scanner's height and tilt; give either it or --scanner-*")
    try:
        code = args.func(args)
        sys.stdout.flush()  # here, so that a closed pipe is found while it can be handled
        return code
    except BrokenPipeError:
        _discard_stdout()
        return EXIT_BROKEN_PIPE
    except TraversaError as exc:
        print(f"traversa: error: {shorten(str(exc), MAX_MESSAGE)}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(
            "traversa: interrupted; finished chunks are kept, run again to resume", file=sys.stderr
        )
        return 130


if __name__ == "__main__":
    sys.exit(main())
