"""The page of one run: summary tables, the plots, key frames; written under ``runs/<page>/``."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from mhbench.reports.keyframes import select_key_frames, write_thumbnails
from mhbench.reports.leaderboard import params_text
from mhbench.reports.plot_map import map_figure
from mhbench.reports.plot_paper import paper_plots
from mhbench.reports.plot_runtime import runtime_figure
from mhbench.reports.plot_timelines import lighting_figure, occlusion_figure
from mhbench.reports.plot_trajectories import Series, trajectory_figure
from mhbench.reports.render import Entry, Plot, write_page
from mhbench.reports.sections import light_changes, recoveries
from mhbench.reports.summary import axis_rows, condition_table, fact_rows, metric_groups
from mhbench.reports.tracks import RunTracks

if TYPE_CHECKING:
    import jinja2

__all__ = ["Plot", "write_run_page"]

MAX_SWITCH_ROWS = 50


def _plots(entry: Entry, tracks: RunTracks | None, out: Path) -> list[Plot]:
    run, scene = entry.run, entry.scene
    plots = []
    if scene is not None:
        series = [Series("tracker", tracks)] if tracks is not None else []
        switches = tracks.id_switches if tracks is not None else None
        plots += [
            Plot(
                "trajectories",
                "Trajectories",
                trajectory_figure(scene, series, out / "trajectories.svg"),
                "Per target (the paper's Fig. 10 layout): X and Y against time for the ground "
                "truth (black) and the track mapped to it (colour), and the signed error "
                "prediction - ground truth per axis (m).",
            ),
            Plot(
                "map",
                "Top-down map",
                map_figure(scene, series, out / "map.svg"),
                "Room, tracking area (yellow), cameras and the floor they see, ground truth "
                "(wide, pale) and tracks (thin) in the colour of their target; grey tracks "
                "are not mapped to any target.",
            ),
            Plot(
                "occlusion",
                "Occlusion timeline",
                occlusion_figure(scene, switches, recoveries(run), out / "occlusion.svg"),
                "Per target, a lane per camera with the occlusion intervals of events.csv; "
                "markers where the target is matched again (filled: same id as before, "
                "hollow: any id, cross: never) and red ticks at identity switches.",
            ),
            Plot(
                "lighting",
                "Lighting timeline",
                lighting_figure(
                    scene,
                    tracks.frame_error_m if tracks is not None else None,
                    light_changes(run),
                    out / "lighting.svg",
                ),
                "Ground-truth lighting condition per camera, light changes (dashed) and the "
                "mean ground-plane error of the mapped tracks per frame (m).",
            ),
        ]
    steps = run.step_seconds
    if steps:
        fps = float(run.info.get("fps") or (scene.fps if scene is not None else 1.0))
        plots.append(
            Plot(
                "runtime",
                "Runtime",
                runtime_figure(steps, run.module_seconds, fps, out / "runtime.svg"),
                "Wall time of each step (and of each module the tracker reports), log "
                "scale; the dashed line is the frame budget of real time.",
            )
        )
    return plots


def _notes(entry: Entry, tracks: RunTracks | None) -> list[str]:
    run, scene = entry.run, entry.scene
    notes = []
    if scene is None:
        where = run.dataset if run.dataset is not None else "(not recorded)"
        notes.append(
            f"The dataset {where} was not found, so the plots of the ground truth, the "
            "timelines and the key frames are left out."
        )
    elif run.info.get("manifest_sha256") not in (None, scene.manifest_sha256):
        notes.append(
            "The dataset's manifest differs from the one this run was made on: the dataset "
            "changed since, and the plots may not match the scores."
        )
    if run.predictions is None:
        notes.append("This run has no predictions.csv: tracks are left out of the plots.")
    if run.info.get("module_seconds") is None and run.step_seconds:
        notes.append("The tracker reports no per-module time.")
    return notes


def write_run_page(
    env: jinja2.Environment,
    entry: Entry,
    tracks: RunTracks | None,
    root: Path,
    comparisons: list[tuple[str, Entry]],
) -> None:
    """Write ``runs/<page>/`` under the site ``root``: index.html, its plots and thumbnails.

    ``comparisons``: (href from the site root, other entry) of the comparison pages.
    """
    out = root / "runs" / entry.page
    out.mkdir(parents=True, exist_ok=True)
    run, scene = entry.run, entry.scene
    key_frames = []
    if scene is not None:
        chosen = select_key_frames(scene, tracks.id_switches if tracks is not None else ())
        key_frames = write_thumbnails(scene, tracks, chosen, out)
    switches = list(tracks.id_switches) if tracks is not None else []
    condition_header, condition_rows = condition_table(run)
    plots = _plots(entry, tracks, out)
    paper, paper_notes = paper_plots(run, scene, tracks, out)
    at = next((i for i, p in enumerate(plots) if p.anchor == "runtime"), len(plots))
    plots[at:at] = paper  # the paper's figures after the timelines, before the runtime
    write_page(
        env,
        "run.html",
        out / "index.html",
        root_prefix="../../",
        entry=entry,
        params=params_text(run.params),
        facts=fact_rows(run, entry.scenario),
        groups=metric_groups(run),
        axis_rows=axis_rows(run),
        plots=plots,
        notes=_notes(entry, tracks) + paper_notes,
        key_frames=key_frames,
        fps=scene.fps if scene is not None else None,
        switches=switches[:MAX_SWITCH_ROWS],
        n_switches=len(switches),
        modules=list(run.module_seconds),
        condition_header=condition_header,
        condition_rows=condition_rows,
        changes=light_changes(run) or [],
        comparisons=comparisons,
    )
