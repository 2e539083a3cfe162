"""The ``mhbench`` command line: thin commands over the library.

Heavy imports (pydantic models, pandas, cv2, bpy) happen inside the commands,
so ``mhbench --help`` stays fast. Every deliberate error is an `MhbenchError`
and reaches the user as one message with exit status 2, never a traceback.
"""

from __future__ import annotations

import sys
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


def _frames(value: str | None) -> tuple[int, int] | None:
    if value is None:
        return None
    try:
        a, b = (int(x) for x in value.split(":"))
    except ValueError:
        raise MhbenchError(
            f"--frames {value!r}: expected A:B with integers A < B, e.g. 0:60"
        ) from None
    if not 0 <= a < b:
        raise MhbenchError(f"--frames {value!r}: expected 0 <= A < B")
    return a, b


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
    resume: Annotated[
        bool, typer.Option(help="Keep the shards an interrupted run finished.")
    ] = False,
    overwrite: Annotated[bool, typer.Option(help="Replace an existing dataset.")] = False,
    blender: Annotated[
        Path | None, typer.Option(help="A Blender executable to use instead of the bpy module.")
    ] = None,
) -> None:
    """Render a scenario (every variant of a sweep) into dataset folders with ground truth."""
    from mhbench.generate import GenerateOptions, generate_all

    if engine not in (None, "cycles", "workbench"):
        raise MhbenchError(f"--engine {engine!r}: expected cycles or workbench")
    if preset not in (None, "quick", "paper"):
        raise MhbenchError(f"--preset {preset!r}: expected quick or paper")
    opts = GenerateOptions(
        workers=workers,
        frames=_frames(frames),
        cameras=tuple(cameras) if cameras else None,
        engine=engine,  # type: ignore[arg-type]
        preset=preset,  # type: ignore[arg-type]
        resume=resume,
        overwrite=overwrite,
        blender=blender,
    )
    for result in generate_all(scenario, output, opts):
        if result.shards_kept:
            typer.echo(
                f"kept {result.shards_kept} of {result.shards_total} shards from the interrupted run"
            )
        if result.complete:
            typer.echo(f"wrote {result.path} ({result.seconds:.0f} s)")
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
        out[key] = yaml.safe_load(value)  # numbers, booleans and strings as written
    return out


@app.command("eval")
def eval_(
    datasets: Annotated[list[Path], typer.Argument(help="Dataset folders.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Results folder.")],
    tracker: Annotated[str | None, typer.Option(help="Registered tracker name.")] = None,
    param: Annotated[list[str] | None, typer.Option(help="Tracker parameter key=value.")] = None,
    tracker_cmd: Annotated[
        str | None, typer.Option(help="Out-of-process tracker: 'CMD {dataset} {output}'.")
    ] = None,
    timeout: Annotated[float, typer.Option(help="Seconds allowed to --tracker-cmd.")] = 3600.0,
    threshold: Annotated[float, typer.Option(help="Matching distance, metres.")] = 0.5,
) -> None:
    """Run a tracker on datasets and score it (CLEAR MOT, Identity, HOTA, per-axis errors)."""
    from mhbench.evaluate import run_tracker_command, score_predictions, write_score

    if (tracker is None) == (tracker_cmd is None):
        raise MhbenchError(
            "give exactly one of --tracker NAME and --tracker-cmd 'CMD {dataset} {output}'"
        )
    failed = []
    for ds in datasets:
        out = output / ds.name
        try:
            if tracker is not None:
                from mhbench.harness import run_tracker
                from mhbench.registry import load_tracker

                result = run_tracker(load_tracker(tracker, **_params(param)), ds, out)
                predictions = out / "predictions.csv"
                speed = f", {result.frames_per_second:.1f} frames/s"
            else:
                predictions = run_tracker_command(tracker_cmd, ds, out, timeout)
                speed = ""
            score = score_predictions(ds, predictions, threshold)
        except MhbenchError as exc:
            failed.append(f"{ds}: {exc}")
            typer.echo(f"failed: {ds}: {exc}", err=True)
            continue
        write_score(score, out, tracker or "tracker-cmd")
        s = score.summary()
        typer.echo(
            f"{ds.name}: MOTA {s['MOTA']:.3f}, IDF1 {s['IDF1']:.3f}, HOTA {s['HOTA']:.3f}{speed}"
        )
    if failed:
        raise MhbenchError(
            f"{len(failed)} of {len(datasets)} runs failed; the others are in {output}"
        )


@app.command()
def score(
    predictions: Annotated[Path, typer.Argument(help="predictions.csv made elsewhere.")],
    dataset: Annotated[Path, typer.Option(help="The dataset it was made on.")],
    output: Annotated[
        Path | None, typer.Option("-o", "--output", help="Write results here.")
    ] = None,
    threshold: Annotated[float, typer.Option(help="Matching distance, metres.")] = 0.5,
) -> None:
    """Score a predictions file against a dataset."""
    from mhbench.evaluate import score_predictions, write_score

    result = score_predictions(dataset, predictions, threshold)
    if output is not None:
        write_score(result, output, predictions.stem)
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


@app.command()
def verify(
    dataset: Annotated[Path, typer.Argument(help="Dataset folder.")],
) -> None:
    """Check a dataset against its manifest and format; report every problem. Exit 2 if any."""
    from mhbench.dataset import verify_dataset

    report = verify_dataset(dataset)
    if not report.ok:
        raise MhbenchError(str(report))
    typer.echo(f"ok: {dataset}")


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``mhbench`` console script; returns the exit status."""
    try:
        app(args=argv, prog_name="mhbench")  # standalone: usage errors exit 2 by themselves
    except MhbenchError as exc:
        typer.echo(f"error: {exc}", err=True)
        return 2
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        return 130
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
