"""The ``mhbench`` command line: thin commands over the library.

Heavy imports (pydantic models, pandas, cv2, bpy) happen inside the commands,
so ``mhbench --help`` stays fast. Every deliberate error is an `MhbenchError`
and reaches the user as one message with exit status 2, never a traceback.
"""

from __future__ import annotations

import signal
import sys
import threading
from pathlib import Path
from typing import Annotated

import typer

from mhbench.errors import MhbenchError

__all__ = ["app", "main"]

app = typer.Typer(
    name="mhbench",
    help="Benchmark and dataset generation for multi-camera 3D multiple-human tracking.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)
scenarios_app = typer.Typer(
    help="List the built-in scenarios, or show one.",
    invoke_without_command=True,
    rich_markup_mode=None,
)
app.add_typer(scenarios_app, name="scenarios")


def _version(value: bool) -> None:
    if value:
        from mhbench import __version__

        typer.echo(f"mhbench {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version.")
    ] = False,
) -> None:
    """Benchmark and dataset generation for multi-camera 3D multiple-human tracking."""


@app.command()
def validate(
    scenarios: Annotated[
        list[str], typer.Argument(help="Scenario files or built-in scenario names.")
    ],
) -> None:
    """Check scenario files; print every problem with file:line:column. Exit 2 if any."""
    from mhbench.scenario import load_scenarios, resolve_scenario

    failed: list[str] = []
    for ref in scenarios:
        try:
            loaded = load_scenarios(resolve_scenario(ref))
        except MhbenchError as exc:
            failed.append(str(exc))
            continue
        for ls in loaded:
            s = ls.scenario
            typer.echo(
                f"ok: {ref}: {s.name} ({s.n_frames} frames at {s.fps:g} fps, "
                f"{len(s.cameras)} cameras, {len(s.humans)} humans)"
            )
    if failed:
        raise MhbenchError("\n\n".join(failed))


@app.command()
def schema(
    output: Annotated[
        Path | None, typer.Option("-o", "--output", help="Write to this file instead of stdout.")
    ] = None,
) -> None:
    """Print the JSON Schema of scenario files (for editor validation)."""
    import json

    from mhbench.scenario import scenario_json_schema

    text = json.dumps(scenario_json_schema(), indent=2, sort_keys=True) + "\n"
    if output is None:
        typer.echo(text, nl=False)
    else:
        from mhbench.dataset.atomic import atomic_write_bytes

        atomic_write_bytes(output, text.encode())


@scenarios_app.callback()
def _scenarios(ctx: typer.Context) -> None:
    """List the built-in scenarios when no subcommand is given."""
    if ctx.invoked_subcommand is not None:
        return
    from mhbench.scenario import builtin_names, builtin_summary

    names = builtin_names()
    width = max(len(n) for n in names)
    for name in names:
        typer.echo(f"{name:<{width}}  {builtin_summary(name)}")


@scenarios_app.command("show")
def scenarios_show(
    name: Annotated[str, typer.Argument(help="Built-in scenario name.")],
    resolved: Annotated[
        bool, typer.Option("--resolved", help="Print every field with its default filled in.")
    ] = False,
) -> None:
    """Print a built-in scenario file (copy it to start your own)."""
    from mhbench.scenario import builtin_path, load_scenario

    path = builtin_path(name)
    if not resolved:
        typer.echo(path.read_text(encoding="utf-8"), nl=False)
        return
    from mhbench.scenario import scenario_to_yaml

    typer.echo(scenario_to_yaml(load_scenario(path).scenario), nl=False)


@scenarios_app.command("family")
def scenarios_family(
    name: Annotated[str | None, typer.Argument(help="Family name; omit to list them.")] = None,
    seed: Annotated[int, typer.Option(help="Seed of the draw.", min=0)] = 0,
    spread: Annotated[
        str | None,
        typer.Option(help="Instead, a table of what seeds A:B draw (rooms, cameras, people)."),
    ] = None,
) -> None:
    """Print the scenario a family draws for a seed, as YAML (validated; same seed, same bytes)."""
    from mhbench.scenario.family import FAMILIES, family_spread, family_yaml, spread_table

    if name is None:
        for fam in FAMILIES.values():
            typer.echo(f"{fam.name}  {fam.description}")
        return
    if spread is not None:
        a, b = _frames(spread, "--spread")  # type: ignore[misc]
        typer.echo(spread_table(family_spread(name, range(a, b))), nl=False)
        return
    typer.echo(family_yaml(name, seed), nl=False)


def _frames(value: str | None, option: str = "--frames") -> tuple[int, int] | None:
    if value is None:
        return None
    try:
        a, b = (int(x) for x in value.split(":"))
    except ValueError:
        raise MhbenchError(
            f"{option} {value!r}: expected A:B with integers A < B, e.g. 0:60"
        ) from None
    if not 0 <= a < b:
        raise MhbenchError(f"{option} {value!r}: expected 0 <= A < B")
    return a, b


ExecutorOption = Annotated[
    str,
    typer.Option(
        help="Where shards render and trackers run: local (this machine: --workers "
        "processes) or ray (a Ray cluster; pip install mhbench[ray]). The outputs are the same."
    ),
]
AddressOption = Annotated[
    str | None,
    typer.Option(help="--executor ray: the cluster's address (default: start a local one)."),
]


@app.command()
def generate(
    scenario: Annotated[str, typer.Argument(help="Scenario file or built-in scenario name.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Folder for the dataset(s).")],
    workers: Annotated[int, typer.Option(help="Blender worker processes.", min=1)] = 1,
    frames: Annotated[
        str | None,
        typer.Option(help="Render only the shards that cover frames A:B (then --resume)."),
    ] = None,
    cameras: Annotated[
        list[str] | None, typer.Option("--cameras", help="Only these cameras (repeat the option).")
    ] = None,
    engine: Annotated[str | None, typer.Option(help="cycles or workbench (fast preview).")] = None,
    preset: Annotated[
        str | None, typer.Option(help="quick (320x240-class, direct light) or paper.")
    ] = None,
    device: Annotated[
        str | None,
        typer.Option(
            help="What renders Cycles: cpu or gpu (OptiX, CUDA, HIP, oneAPI or Metal); default "
            "the scenario's render.device, cpu. Not part of the scenario; Workbench ignores it."
        ),
    ] = None,
    resume: Annotated[
        bool, typer.Option(help="Keep the shards an interrupted run finished.")
    ] = False,
    overwrite: Annotated[bool, typer.Option(help="Replace an existing dataset.")] = False,
    blender: Annotated[
        Path | None, typer.Option(help="A Blender executable to use instead of the bpy module.")
    ] = None,
    seal: Annotated[
        Path | None,
        typer.Option(
            help="Seal each dataset: OUTPUT/<name> holds no ground truth, its truth bundle "
            "goes to SEAL/<name> (score it with --truth SEAL)."
        ),
    ] = None,
    executor: ExecutorOption = "local",
    address: AddressOption = None,
) -> None:
    """Render a scenario (every variant of a sweep) into dataset folders with ground truth."""
    from mhbench.generate import GenerateOptions, generate_all

    if engine not in (None, "cycles", "workbench"):
        raise MhbenchError(f"--engine {engine!r}: expected cycles or workbench")
    if preset not in (None, "quick", "paper"):
        raise MhbenchError(f"--preset {preset!r}: expected quick or paper")
    if device not in (None, "cpu", "gpu"):
        raise MhbenchError(f"--device {device!r}: expected cpu or gpu")
    opts = GenerateOptions(
        workers=workers,
        frames=_frames(frames),
        cameras=tuple(cameras) if cameras else None,
        engine=engine,  # type: ignore[arg-type]
        preset=preset,  # type: ignore[arg-type]
        resume=resume,
        overwrite=overwrite,
        blender=blender,
        device=device,  # type: ignore[arg-type]
        executor=executor,
        address=address,
    )
    for result in generate_all(scenario, output, opts, seal=seal):
        if result.shards_kept:
            typer.echo(
                f"kept {result.shards_kept} of {result.shards_total} shards from the interrupted run"
            )
        if result.complete:
            typer.echo(f"wrote {result.path} ({result.seconds:.0f} s)")
            if seal is not None:
                typer.echo(f"sealed: its truth bundle is {seal / result.path.name}")
        else:
            typer.echo(
                f"rendered {result.shards_done} of {result.shards_total} shards into {result.path}; "
                "run the same command with --resume (and without --frames) to finish"
            )


def _params(items: list[str] | None) -> dict:
    import yaml

    out = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise MhbenchError(f"--param {item!r}: expected key=value, e.g. noise_m=0.1")
        # numbers, true/false, lists and strings as written; YAML 1.1's other booleans
        # (on, off, yes, no) stay strings, since parameters such as occlusion=off mean them
        word = value.strip().lower() in {"on", "off", "yes", "no", "y", "n"}
        out[key] = value.strip() if word else yaml.safe_load(value)
    return out


def _eval_protocol(tracker: str | None, protocol: str | None) -> str:
    """``--protocol`` as given, else the tracker's own (oracle: oracle; others: initial);
    refused where the tracker may not run under it."""
    from mhbench.protocol import check_protocol, default_protocol
    from mhbench.registry import tracker_entries

    entry = tracker_entries().get(tracker) if tracker is not None else None
    cls = entry.cls if entry is not None else None
    chosen = protocol if protocol is not None else default_protocol(cls)
    check_protocol(chosen, cls, tracker or "tracker-cmd")
    return chosen


TrackerOption = Annotated[str | None, typer.Option(help="Registered tracker name.")]
ParamOption = Annotated[list[str] | None, typer.Option(help="Tracker parameter key=value.")]
TrackerCmdOption = Annotated[
    str | None,
    typer.Option(
        help="Out-of-process tracker: 'CMD {dataset} {output}' ({dataset}: its public view)."
    ),
]


@app.command("eval")
def eval_(
    datasets: Annotated[
        list[Path], typer.Argument(help="Dataset folders, or WILDTRACK / MultiviewX folders.")
    ],
    output: Annotated[Path, typer.Option("-o", "--output", help="Results folder.")],
    tracker: TrackerOption = None,
    param: ParamOption = None,
    tracker_cmd: TrackerCmdOption = None,
    protocol: Annotated[
        str | None,
        typer.Option(
            help="What the tracker sees: initial (frames, calibration, the plates of frame "
            "0's light; the default), all-plates (every light state's plate: prior "
            "knowledge) or oracle (the ground truth: the oracle's default and only protocol)."
        ),
    ] = None,
    timeout: Annotated[
        float,
        typer.Option(
            help="Seconds allowed to the tracker per dataset; a registered tracker then runs "
            "in a child process. 0: no limit (a registered tracker runs in this process)."
        ),
    ] = 3600.0,
    threshold: Annotated[float, typer.Option(help="Matching distance, metres.")] = 0.5,
    report: Annotated[
        bool, typer.Option(help="Write the HTML report of the runs to OUTPUT/report/.")
    ] = True,
    truth: Annotated[
        Path | None,
        typer.Option(
            help="Truth bundle of a sealed dataset, or a folder of bundles named after the "
            "datasets (what generate --seal writes)."
        ),
    ] = None,
    executor: ExecutorOption = "local",
    address: AddressOption = None,
    workers: Annotated[
        int, typer.Option(help="--executor local: runs at once (one per dataset).", min=1)
    ] = 1,
) -> None:
    """Run a tracker on the public view of datasets (what --protocol allows) and score it;
    results per dataset in OUTPUT/<dataset name>/, one summary row per dataset (and their
    combination) in OUTPUT/summary.csv, and an HTML report in OUTPUT/report/."""
    from mhbench.evaluate import RunConfig, RunOutcome, evaluate_runs
    from mhbench.executor import make_executor

    if (tracker is None) == (tracker_cmd is None):
        raise MhbenchError(
            "give exactly one of --tracker NAME and --tracker-cmd 'CMD {dataset} {output}'"
        )
    if timeout < 0:
        raise MhbenchError(f"--timeout must be >= 0 seconds, got {timeout:g}")
    chosen = _eval_protocol(tracker, protocol)
    label = f"{tracker or 'tracker-cmd'}, {chosen}"

    def show(outcome: RunOutcome) -> None:
        if outcome.score is None:
            typer.echo(f"failed: {outcome.dataset} [{label}]: {outcome.error}", err=True)
            return
        r, run = outcome.row, outcome.run
        speed = f", {run.frames_per_second:.1f} frames/s" if run else ""
        typer.echo(
            f"{outcome.name} [{label}]: MOTA {r['MOTA']:.3f}, IDF1 {r['IDF1']:.3f}, "
            f"HOTA {r['HOTA']:.3f}{speed}"
        )

    config = RunConfig(
        tracker=tracker,
        params=_params(param),
        tracker_cmd=tracker_cmd,
        protocol=chosen,
        timeout_s=timeout,
        threshold_m=threshold,
        truth=truth,
    )
    runner = make_executor(executor, workers, address)
    result = evaluate_runs(datasets, output, config, executor=runner, report=report, on_run=show)
    if result.report is not None:
        typer.echo(f"report: {result.report}")
    if result.failed:
        raise MhbenchError(
            f"{len(result.failed)} of {len(datasets)} runs failed; the others are in {output}"
        )


@app.command()
def suite(
    name: Annotated[
        str, typer.Argument(help="Suite: dev (tune here), test or robots (report here).")
    ],
    output: Annotated[Path, typer.Option("-o", "--output", help="Suite folder (shared by runs).")],
    tracker: TrackerOption = None,
    param: ParamOption = None,
    tracker_cmd: TrackerCmdOption = None,
    protocol: Annotated[
        str | None,
        typer.Option(help="What the tracker may see: initial (default) or all-plates."),
    ] = None,
    quick: Annotated[bool, typer.Option(help="Render with the quick preset (320x240).")] = False,
    data: Annotated[
        Path | None, typer.Option(help="Dataset cache folder (default OUTPUT/datasets).")
    ] = None,
    workers: Annotated[int, typer.Option(help="Blender worker processes.", min=1)] = 2,
    timeout: Annotated[float, typer.Option(help="Seconds allowed per tracker run.")] = 3600.0,
    threshold: Annotated[float, typer.Option(help="Matching distance, metres.")] = 0.5,
    rank_by: Annotated[str, typer.Option(help="Metric the leaderboard ranks by.")] = "MOTA",
    report: Annotated[
        bool, typer.Option(help="Write the HTML report of the suite to OUTPUT/report/.")
    ] = True,
    blender: Annotated[
        Path | None, typer.Option(help="A Blender executable to use instead of the bpy module.")
    ] = None,
    executor: ExecutorOption = "local",
    address: AddressOption = None,
) -> None:
    """Generate a suite's datasets (what is not cached), run one tracker configuration on
    every scenario, and write OUTPUT/leaderboard.md with means and bootstrap intervals."""
    import time

    from mhbench.suite import get_suite, run_suite

    if (tracker is None) == (tracker_cmd is None):
        raise MhbenchError(
            "give exactly one of --tracker NAME and --tracker-cmd 'CMD {dataset} {output}'"
        )
    chosen = get_suite(name)
    t0 = time.perf_counter()
    result = run_suite(
        chosen,
        output,
        tracker=tracker,
        params=_params(param),
        tracker_cmd=tracker_cmd,
        protocol=_eval_protocol(tracker, protocol),
        quick=quick,
        data_dir=data,
        workers=workers,
        timeout_s=timeout,
        threshold_m=threshold,
        blender=blender,
        rank_by=rank_by,
        echo=typer.echo,
        executor=executor,
        address=address,
    )
    board = output / "leaderboard.md"
    means = result.means()
    typer.echo(
        f"suite {chosen.name} [{result.label}, {result.protocol}]: "
        + ", ".join(
            f"{m} {means[m]['mean']:.3f} [{means[m]['low']:.3f}, {means[m]['high']:.3f}]"
            for m in ("MOTA", "IDF1", "HOTA")
        )
        + f" over {len(result.rows) - len(result.failed)} scenarios "
        f"({time.perf_counter() - t0:.0f} s; rendering {result.generate_s:.0f} s)"
    )
    typer.echo(f"leaderboard: {board}")
    if report:
        from mhbench.reports import write_suite_report

        typer.echo(f"report: {write_suite_report(output)}")
    if result.failed:
        raise MhbenchError(
            f"{len(result.failed)} of {len(result.rows)} runs failed:\n" + "\n".join(result.failed)
        )


@app.command()
def score(
    predictions: Annotated[Path, typer.Argument(help="predictions.csv made elsewhere.")],
    dataset: Annotated[
        Path, typer.Option(help="The dataset it was made on (or a WILDTRACK / MultiviewX folder).")
    ],
    output: Annotated[
        Path | None, typer.Option("-o", "--output", help="Write results here.")
    ] = None,
    threshold: Annotated[float, typer.Option(help="Matching distance, metres.")] = 0.5,
    truth: Annotated[
        Path | None,
        typer.Option(help="Truth bundle of a sealed dataset (or a folder of bundles by name)."),
    ] = None,
    protocol: Annotated[
        str | None,
        typer.Option(
            help="The protocol the predictions were made under, as their maker declares it "
            "(initial, all-plates); recorded as 'declared: NAME'. Default: not recorded."
        ),
    ] = None,
    suite: Annotated[str | None, typer.Option(help="The suite they belong to, if any.")] = None,
) -> None:
    """Score a predictions file against a dataset (a sealed one against its --truth bundle)."""
    from mhbench.evaluate import score_predictions, write_score
    from mhbench.protocol import get_protocol

    declared = None if protocol is None else f"declared: {get_protocol(protocol).name}"
    result = score_predictions(dataset, predictions, threshold, truth=truth)
    if output is not None:
        write_score(result, output, predictions.stem, protocol=declared, suite=suite)
    for key, value in result.summary().items():
        typer.echo(f"{key}: {value:.6g}")


@app.command()
def trackers() -> None:
    """List the registered tracker plug-ins and their parameters."""
    import inspect

    from mhbench.registry import tracker_entries

    entries = tracker_entries()
    if not entries:
        typer.echo("no trackers registered (entry-point group mhbench.trackers)")
    for name, entry in entries.items():
        if entry.cls is None:
            typer.echo(f"{name}  BROKEN ({entry.target}): {entry.error}")
            continue
        params = ", ".join(
            k if v is inspect.Parameter.empty else f"{k}={v!r}"
            for k, v in entry.cls.default_params().items()
        )
        typer.echo(f"{name}  {entry.target}  ({params})")


@app.command("train-verifier")
def train_verifier(
    datasets: Annotated[list[Path], typer.Argument(help="Training dataset folders.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Model JSON to write.")],
    features: Annotated[
        str, typer.Option(help="Feature kind: shape, hog, silhouette or shape+hog.")
    ] = "shape",
    c: Annotated[float, typer.Option("--C", help="SVM regularisation C (larger: less).")] = 1.0,
    every: Annotated[int, typer.Option(help="Take every N-th frame.", min=1)] = 1,
    test: Annotated[
        list[Path] | None, typer.Option(help="Held-out dataset, scored (repeat).")
    ] = None,
) -> None:
    """Train the reference tracker's person verifier (a linear SVM) on generated datasets."""
    import shlex

    from mhbench.trackers.reference.verifier import FeatureSpec
    from mhbench.trackers.reference.verifier_train import format_score
    from mhbench.trackers.reference.verifier_train import train_verifier as train

    args = ["mhbench", "train-verifier", *map(str, datasets), "-o", str(output)]
    args += ["--features", features, "--C", repr(c), "--every", str(every)]
    for t in test or []:
        args += ["--test", str(t)]
    model, train_score, test_score = train(
        datasets,
        output,
        spec=FeatureSpec(kind=features),
        C=c,
        test=test or (),
        every=every,
        command=shlex.join(args),
    )
    typer.echo(f"trained on {train_score['n']} points: {model.provenance['kind_counts']}")
    typer.echo("training points:\n" + format_score(train_score))
    if test_score is not None:
        typer.echo("held-out points:\n" + format_score(test_score))
    typer.echo(f"wrote {output}")


@app.command("train-lighting")
def train_lighting(
    datasets: Annotated[list[Path], typer.Argument(help="Training dataset folders.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Model JSON to write.")],
    bins: Annotated[int, typer.Option(help="V-histogram bins N.", min=1, max=256)] = 32,
    c: Annotated[float, typer.Option("--C", help="SVM regularisation C (larger: less).")] = 100.0,
    balanced: Annotated[
        bool, typer.Option("--balanced", help="Weigh every class equally, not every image.")
    ] = False,
    test: Annotated[
        list[Path] | None, typer.Option(help="Held-out dataset, every image (repeat).")
    ] = None,
    all_images: Annotated[
        bool,
        typer.Option(help="Train on every image of lighting.csv, not extras/lighting_train.csv."),
    ] = False,
) -> None:
    """Train the reference tracker's lighting classifier (V histograms, Crammer-Singer SVM)."""
    import shlex

    from mhbench.trackers.reference.lighting import format_confusion
    from mhbench.trackers.reference.lighting import train_lighting as train

    args = ["mhbench", "train-lighting", *map(str, datasets), "-o", str(output)]
    args += ["--bins", str(bins), "--C", repr(c)]
    for t in test or []:
        args += ["--test", str(t)]
    args += ["--balanced"] if balanced else []
    args += ["--all-images"] if all_images else []
    report = train(
        datasets,
        output,
        bins=bins,
        C=c,
        balanced=balanced,
        test=test or (),
        every_image=all_images,
        command=shlex.join(args),
    )
    counts = ", ".join(f"{k} {v}" for k, v in report.model.provenance["class_counts"].items())
    typer.echo(f"trained on {report.train.n_images} images ({counts})")
    if not report.model.provenance["converged"]:
        typer.echo("note: the SVM solver stopped at its iteration limit before converging")
    typer.echo(f"train accuracy {report.train.accuracy:.4f}")
    typer.echo(format_confusion(report.train.confusion, report.train.classes))
    if report.test is not None:
        typer.echo(f"held-out accuracy {report.test.accuracy:.4f} on {report.test.n_images} images")
        typer.echo(format_confusion(report.test.confusion, report.test.classes))
    typer.echo(f"wrote {output}")


@app.command("score-lighting")
def score_lighting(
    sources: Annotated[
        list[Path],
        typer.Argument(help="Dataset folders (every image of lighting.csv) or image-set files."),
    ],
    model: Annotated[
        Path | None, typer.Option(help="Model JSON; the shipped model when omitted.")
    ] = None,
    json_out: Annotated[
        Path | None, typer.Option("--json", help="Also write the scores and errors as JSON.")
    ] = None,
    errors: Annotated[
        bool, typer.Option("--errors", help="List every misclassified image.")
    ] = False,
) -> None:
    """Score a lighting classifier: accuracy and confusion matrix per dataset and overall."""
    import json

    from mhbench.trackers.reference.lighting import (
        LightingClassifier,
        evaluate_lighting,
        format_confusion,
        read_lighting_sources,
    )

    clf = LightingClassifier.default() if model is None else LightingClassifier.load(model)
    result = evaluate_lighting(clf, read_lighting_sources(sources, clf.bins))
    typer.echo(f"model: {model or 'shipped (data/lighting_svm.json)'}")
    width = max(len(s.name) for s in result.sets)
    for s, sc in zip(result.sets, result.scores, strict=True):
        typer.echo(
            f"{s.name.ljust(width)}  {sc.n_images:6d} images  accuracy {sc.accuracy:.4f}  "
            f"confusion {sc.confusion.tolist()}"
        )
    total = result.total
    typer.echo(f"all: accuracy {total.accuracy:.4f} on {total.n_images} images")
    typer.echo(format_confusion(total.confusion, total.classes))
    if errors:
        for e in result.errors():
            clipped = "-" if e["clipped"] is None else f"{e['clipped']:.3f}"
            typer.echo(
                f"error: {e['dataset']} {e['camera']} frame {e['frame']}: {e['truth']} "
                f"called {e['predicted']} (light_level {e['light_level']:.3f}, clipped {clipped})"
            )
    if json_out is not None:
        from mhbench.dataset.atomic import atomic_write_bytes

        data = {"model": str(model) if model else "shipped", **result.to_json()}
        atomic_write_bytes(json_out, (json.dumps(data, indent=1) + "\n").encode("utf-8"))
        typer.echo(f"wrote {json_out}")


@app.command()
def verify(
    dataset: Annotated[Path, typer.Argument(help="Dataset folder.")],
    truth: Annotated[
        Path | None,
        typer.Option(help="Also check this truth bundle of the (sealed) dataset."),
    ] = None,
    against: Annotated[
        Path | None,
        typer.Option(
            help="A published dataset's manifest.json (or folder): compare under the "
            "same-bytes contract (docs/dataset-format.md)."
        ),
    ] = None,
) -> None:
    """Check a dataset against its manifest and format (and a truth bundle against the
    dataset it is bound to; a regeneration against a published dataset); report every
    problem. Exit 2 if any."""
    from mhbench.dataset import verify_dataset
    from mhbench.dataset.truth import find_bundle
    from mhbench.dataset.verify import verify_truth

    reports = [verify_dataset(dataset)]
    if truth is not None:
        reports.append(verify_truth(find_bundle(truth, dataset), dataset))
    if not all(r.ok for r in reports):
        raise MhbenchError("\n".join(str(r) for r in reports if not r.ok))
    for r in reports:
        typer.echo(f"ok: {r.root}")
    if against is not None:
        from mhbench.dataset.compare import compare_datasets

        compared = compare_datasets(dataset, against)
        if not compared.ok:
            raise MhbenchError(str(compared))
        typer.echo(str(compared))


@app.command()
def seal(
    dataset: Annotated[Path, typer.Argument(help="A finished dataset with ground truth.")],
    public: Annotated[Path, typer.Option(help="Folder for the public dataset (no ground truth).")],
    truth: Annotated[Path, typer.Option(help="Folder for the truth bundle bound to it.")],
    overwrite: Annotated[
        bool, typer.Option(help="Replace an existing public dataset and truth bundle.")
    ] = False,
) -> None:
    """Split a dataset into a public dataset to hand out and a truth bundle to score it with
    (mhbench score/eval --truth). PUBLIC may be DATASET itself: it is then sealed in place."""
    from mhbench.dataset.seal import seal_dataset

    result = seal_dataset(dataset, public, truth, overwrite=overwrite)
    typer.echo(f"public dataset: {result.public}")
    typer.echo(f"truth bundle: {result.truth} (bound to {result.public_manifest_sha256})")


@app.command()
def export(
    dataset: Annotated[Path, typer.Argument(help="A dataset with ground truth.")],
    format_: Annotated[
        str, typer.Option("--format", help="wildtrack, multiviewx or mot (docs/interop.md).")
    ],
    output: Annotated[Path, typer.Option("-o", "--output", help="Folder to write.")],
    grid: Annotated[
        str | None,
        typer.Option(
            help="Ground grid of wildtrack/multiviewx: auto (from the tracking area, the "
            "default) or the stock grid of the format (wildtrack, multiviewx), refused when "
            "the scene does not fit stock MVDet."
        ),
    ] = None,
    step: Annotated[
        int, typer.Option(help="Export every N-th frame from 0 (WILDTRACK annotates every 5th).")
    ] = 1,
    overwrite: Annotated[bool, typer.Option(help="Replace an existing output folder.")] = False,
) -> None:
    """Export a dataset in a layout other code reads (WILDTRACK, MultiviewX, MOTChallenge);
    the folder appears only when complete."""
    from mhbench.export import export_dataset

    out = export_dataset(dataset, format_, output, step=step, grid=grid, overwrite=overwrite)
    typer.echo(f"wrote {out}")


@app.command("import")
def import_(
    folder: Annotated[Path, typer.Argument(help="A WILDTRACK or MultiviewX folder.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Dataset folder to write.")],
    fps: Annotated[
        float | None,
        typer.Option(help="Frames per second of the annotated frames (default: 2, the releases')."),
    ] = None,
    overwrite: Annotated[bool, typer.Option(help="Replace an existing dataset.")] = False,
) -> None:
    """Convert a WILDTRACK or MultiviewX folder into an mhbench dataset (what eval and score
    do by themselves in a temporary folder; docs/interop.md)."""
    from mhbench.export.importer import import_layout

    typer.echo(f"wrote {import_layout(folder, output, fps=fps, overwrite=overwrite)}")


@app.command()
def report(
    results: Annotated[
        list[Path], typer.Argument(help="Results folders (mhbench eval -o) or run folders.")
    ],
    output: Annotated[Path, typer.Option("-o", "--output", help="Site folder to write.")],
    open_: Annotated[bool, typer.Option("--open", help="Open the site in a web browser.")] = False,
    serve: Annotated[
        bool, typer.Option("--serve", help="Serve the site on localhost until Ctrl-C.")
    ] = False,
    port: Annotated[int, typer.Option(help="Port for --serve (0: any free port).")] = 8000,
) -> None:
    """Build a static HTML report (leaderboard, run pages, comparisons); print its index path."""
    from mhbench.reports.command import report as build_report

    build_report(results, output, open_browser=open_, serve=serve, port=port, echo=typer.echo)


@app.command("paper-figures")
def paper_figures(
    run: Annotated[Path, typer.Argument(help="A run folder (with results.json).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Folder to write into.")],
) -> None:
    """Draw the paper's Fig. 12, 13 and 14 of a run as SVG files; print each file written
    and why a figure is left out."""
    from mhbench.reports.plot_paper import write_paper_figures

    files, notes = write_paper_figures(run, output)
    for f in files:
        typer.echo(str(f))
    for note in notes:
        typer.echo(note, err=True)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``mhbench`` console script; returns the exit status.

    SIGTERM (what ``timeout``, ``kill`` and batch schedulers send) is handled as Ctrl-C:
    cleanup runs (temporary public views, which hold ground truth under the oracle
    protocol, are removed; generate keeps its work folder for ``--resume``), exit 143.
    """
    terminated = []

    def on_sigterm(signum: int, frame: object) -> None:
        terminated.append(signum)
        raise KeyboardInterrupt

    in_main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, on_sigterm) if in_main_thread else None
    try:
        app(args=argv, prog_name="mhbench")  # standalone: usage errors exit 2 by themselves
    except MhbenchError as exc:
        typer.echo(f"error: {exc}", err=True)
        return 2
    except OSError as exc:  # the machine's answer (a folder not writable, a read-only disk)
        where = f"{exc.filename}: " if exc.filename else ""
        typer.echo(f"error: {where}{exc.strerror or exc}", err=True)
        return 2
    except KeyboardInterrupt:  # typer turns it into SystemExit(130); this is in case not
        code: object = 130
    except SystemExit as exc:
        code = exc.code
    else:
        return 0
    finally:
        if in_main_thread:
            signal.signal(signal.SIGTERM, previous)
    if code == 130:
        typer.echo("terminated" if terminated else "interrupted", err=True)
        return 143 if terminated else 130
    return code if isinstance(code, int) else (0 if code is None else 1)


if __name__ == "__main__":
    sys.exit(main())
