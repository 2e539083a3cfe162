"""Suites: named sets of scenarios, run end to end, scored with their spread.

``dev`` is for tuning (the paper's scenarios and family seeds 0-999);
``test`` is for reporting (family seeds 1000-1999, never tuned on).
`run_suite` generates the datasets a cache does not hold yet, runs one
tracker configuration on each under one protocol, and writes its runs;
`write_leaderboard` ranks every configuration run on a suite by the mean of
a metric over its scenarios, each mean with a bootstrap interval, and marks
two neighbours whose paired difference holds 0 as a tie
(`mhbench.metrics.bootstrap`). docs/benchmark-protocol.md says what may be
tuned on which suite.

Layout of a suite folder ``OUT``::

    OUT/datasets/<quick|full>/<scenario>/     the cached datasets (``--data`` elsewhere)
    OUT/runs/<configuration>/<scenario>/      one run: predictions, run.json, results.json
    OUT/runs/<configuration>/suite.json       the configuration, its per-scenario rows, means
    OUT/leaderboard.{md,csv,json}             every configuration of every protocol
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import pandas as pd
from pydantic import BaseModel, ConfigDict, ValidationError, create_model

from mhbench.dataset.atomic import atomic_write_bytes
from mhbench.errors import UserInputError, validation_lines

if TYPE_CHECKING:
    from mhbench.evaluate import RunOutcome

__all__ = [
    "LEADERBOARD_METRICS",
    "SUITES",
    "Suite",
    "SuiteRun",
    "SuiteScenario",
    "configuration_label",
    "get_suite",
    "prepare_dataset",
    "run_suite",
    "suite_names",
    "write_leaderboard",
]

DEV_SEEDS = range(0, 14)
"""Family seeds of the ``dev`` suite (tune here); seeds 0-999 are the dev range."""
TEST_SEEDS = range(1000, 1020)
"""Family seeds of the ``test`` suite (report here); seeds 1000-1999 are the test range."""
PAPER_SCENARIOS = (
    "paper-five-targets",
    "paper-lab-three",
    "paper-identical-pair",
    "paper-lighting-fusion",
    "paper-light-change",
    "paper-robot",
)

MACHINE_SCENARIOS = ("robot-corner", "robot-long-arm", "box-trolley")
"""Dev scenarios with machines in view: held out for the person verifier's first model,
its training data since (docs/reference-tracker.md, "Person verification")."""
ROBOT_SCENARIOS = ("robot-two-arms", "cart-crossing")
"""Held-out machines in view: written before the verifier's second model was fitted, never
tuned on."""

RowStatus = Literal["ok", "failed"]
"""A scenario row's ``status`` in ``suite.json``."""

LEADERBOARD_METRICS: dict[str, bool] = {
    "MOTA": True,
    "IDF1": True,
    "HOTA": True,
    "IDSW": False,
    "RMSE_x": False,
    "RMSE_y": False,
    "occl_keep_identity": True,
    "light_longest_loss_s": False,
    "fps": True,
}
"""Metrics shown with their interval over scenarios -> whether higher is better."""


@dataclass(frozen=True)
class SuiteScenario:
    """One scenario of a suite: a built-in (``builtin``) or a family draw (``family``, ``seed``)."""

    name: str
    builtin: str | None = None
    family: str | None = None
    seed: int | None = None

    def text(self) -> str:
        """The scenario file's YAML text."""
        if self.builtin is not None:
            from mhbench.scenario import builtin_path

            return builtin_path(self.builtin).read_text(encoding="utf-8")
        from mhbench.scenario.family import family_yaml

        assert self.family is not None and self.seed is not None
        return family_yaml(self.family, self.seed)


@dataclass(frozen=True)
class Suite:
    """A named set of scenarios and what it is for."""

    name: str
    purpose: str
    scenarios: tuple[SuiteScenario, ...]


def _family(name: str, seeds: range) -> tuple[SuiteScenario, ...]:
    return tuple(SuiteScenario(f"{name}-s{s}", family=name, seed=s) for s in seeds)


SUITES: dict[str, Suite] = {
    s.name: s
    for s in (
        Suite(
            "dev",
            "tune here: the paper's scenarios, three with machines in view and 'lab' family "
            f"seeds {DEV_SEEDS.start}-{DEV_SEEDS.stop - 1}",
            tuple(SuiteScenario(n, builtin=n) for n in (*PAPER_SCENARIOS, *MACHINE_SCENARIOS))
            + _family("lab", DEV_SEEDS),
        ),
        Suite(
            "test",
            f"report here, never tune: 'lab' family seeds {TEST_SEEDS.start}-{TEST_SEEDS.stop - 1}",
            _family("lab", TEST_SEEDS),
        ),
        Suite(
            "robots",
            "report here, never tune: robot arms and moving boxes in other layouts than the "
            "dev scenarios (" + ", ".join(ROBOT_SCENARIOS) + ")",
            tuple(SuiteScenario(n, builtin=n) for n in ROBOT_SCENARIOS),
        ),
    )
}
"""The built-in suites, by name."""


def suite_names() -> list[str]:
    """Names of the built-in suites."""
    return list(SUITES)


def get_suite(name: str) -> Suite:
    """The built-in suite ``name``; `UserInputError` listing the suites otherwise."""
    if name not in SUITES:
        raise UserInputError(f"no suite named {name!r}; suites: {', '.join(SUITES)}")
    return SUITES[name]


def configuration_label(tracker: str, params: dict[str, Any]) -> str:
    """A configuration's name: the tracker, then its non-default parameters as given
    (``reference`` or ``reference[tracks__detection_sigma_m=0]``)."""
    if not params:
        return tracker
    return tracker + "[" + ",".join(f"{k}={params[k]}" for k in sorted(params)) + "]"


def _folder_name(label: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.=,+-]+", "_", label).strip("_")[:120] or "run"


# ----------------------------------------------------------------------------- datasets


def prepare_dataset(
    scenario: SuiteScenario,
    data_dir: Path,
    *,
    quick: bool,
    workers: int = 1,
    blender: Path | None = None,
    executor: str = "local",
    address: str | None = None,
) -> tuple[Path, float]:
    """The dataset of ``scenario`` under ``data_dir / ('quick' | 'full')``, generated unless
    a verified dataset of exactly this scenario and preset is there already (its shards
    rendered by the executor named ``executor``, `mhbench.executor.make_executor`).

    Returns its folder and the seconds spent generating (0 when cached).
    """
    from mhbench.dataset import verify_dataset
    from mhbench.dataset.manifest import load_manifest
    from mhbench.generate import GenerateOptions
    from mhbench.generate.display import progress_display
    from mhbench.generate.pipeline import generate, planned_scenario
    from mhbench.scenario import load_scenario

    folder = data_dir / ("quick" if quick else "full")
    source = folder / "scenarios" / f"{scenario.name}.yaml"
    text = scenario.text()
    if not source.is_file() or source.read_text(encoding="utf-8") != text:
        atomic_write_bytes(source, text.encode("utf-8"))
    loaded = load_scenario(source)
    opts = GenerateOptions(workers=workers, preset="quick" if quick else None, blender=blender)
    expected = planned_scenario(loaded, opts).content_hash()
    dataset = folder / loaded.scenario.name
    if (dataset / "manifest.json").is_file():
        manifest = load_manifest(dataset / "manifest.json")
        if manifest.scenario_hash == expected and verify_dataset(dataset).ok:
            return dataset, 0.0
    opts = GenerateOptions(
        workers=workers,
        preset=opts.preset,
        blender=blender,
        resume=True,
        overwrite=dataset.exists(),
        executor=executor,
        address=address,
    )
    with progress_display(loaded.scenario.name) as bar:
        result = generate(loaded, folder, opts, progress_bar=bar)
    return result.path, result.seconds


# ----------------------------------------------------------------------------- runs


@dataclass(frozen=True)
class SuiteRun:
    """One configuration run over a suite: per-scenario summary rows and the time spent."""

    suite: str
    label: str
    tracker: str
    params: dict[str, Any]
    protocol: str
    quick: bool
    rows: tuple[dict[str, Any], ...]
    generate_s: float
    evaluate_s: float
    failed: tuple[str, ...] = field(default=())

    def means(self) -> dict[str, dict[str, float]]:
        """Metric -> {mean, low, high, n} over the scenarios that ran."""
        from mhbench.metrics.bootstrap import mean_interval

        ok = [r for r in self.rows if r.get("status") == "ok"]
        out = {}
        for metric in LEADERBOARD_METRICS:
            iv = mean_interval([float(r.get(metric, float("nan"))) for r in ok])
            out[metric] = {"mean": iv.mean, "low": iv.low, "high": iv.high, "n": iv.n}
        return out


def run_suite(
    suite: Suite,
    out_dir: Path,
    *,
    tracker: str | None = None,
    params: dict[str, Any] | None = None,
    tracker_cmd: str | None = None,
    protocol: str = "initial",
    quick: bool = False,
    data_dir: Path | None = None,
    workers: int = 1,
    timeout_s: float = 3600.0,
    threshold_m: float = 0.5,
    blender: Path | None = None,
    rank_by: str = "MOTA",
    echo: Callable[[str], None] = print,
    executor: str = "local",
    address: str | None = None,
) -> SuiteRun:
    """Generate what is not cached, run the configuration on every scenario of ``suite``
    under ``protocol``, write ``out_dir/runs/<configuration>/`` and the leaderboard
    (`write_leaderboard`, ranked by ``rank_by``). ``executor``: where shards render and
    the runs go (`mhbench.executor.make_executor`; ``ray`` at ``address``): a run starts
    as soon as its dataset is there, while the next renders.

    A scenario whose run fails is listed in ``failed`` and left out of the means
    (the leaderboard says how many); the others still run.
    """
    from mhbench.evaluate import RunConfig, evaluate_runs
    from mhbench.executor import make_executor
    from mhbench.protocol import check_protocol
    from mhbench.registry import load_tracker

    params = dict(params or {})
    config = RunConfig(
        tracker=tracker,
        params=params,
        tracker_cmd=tracker_cmd,
        protocol=protocol,
        timeout_s=timeout_s,
        threshold_m=threshold_m,
        suite=suite.name,
    )
    _check_rank_by(rank_by)
    if tracker is not None:  # refuse unknown trackers, parameters, protocols before rendering
        check_protocol(protocol, type(load_tracker(tracker, **params)), tracker)
    else:
        check_protocol(protocol, None, "tracker-cmd")
    name = tracker if tracker is not None else "tracker-cmd"
    label = configuration_label(name, params) if tracker_cmd is None else f"cmd[{tracker_cmd}]"
    data = data_dir if data_dir is not None else out_dir / "datasets"
    runs = out_dir / "runs" / _folder_name(label)
    generate_s = 0.0

    def datasets() -> Iterator[Path]:  # each rendered (or found cached) just before its run
        nonlocal generate_s
        for i, sc in enumerate(suite.scenarios, 1):
            echo(f"[{i}/{len(suite.scenarios)}] {sc.name}")
            dataset, seconds = prepare_dataset(
                sc,
                data,
                quick=quick,
                workers=workers,
                blender=blender,
                executor=executor,
                address=address,
            )
            generate_s += seconds
            yield dataset

    def show(outcome: RunOutcome) -> None:
        if outcome.status != "ok":
            echo(f"  {outcome.name} failed: {outcome.error}")
        else:
            r = outcome.row
            echo(
                f"  {outcome.name}: MOTA {r['MOTA']:.3f}, IDF1 {r['IDF1']:.3f}, "
                f"HOTA {r['HOTA']:.3f}"
            )

    runner = make_executor(executor, 1, address)  # runs one at a time locally, as before
    done = evaluate_runs(
        datasets(), runs, config, executor=runner, summary=False, report=False, on_run=show
    )
    pairs = list(zip(suite.scenarios, done.outcomes, strict=True))
    rows = [{"scenario": sc.name, **outcome.row} for sc, outcome in pairs]
    failed = [f"{sc.name}: {outcome.error}" for sc, outcome in pairs if outcome.status != "ok"]
    result = SuiteRun(
        suite.name,
        label,
        name,
        params,
        protocol,
        quick,
        tuple(rows),
        generate_s,
        done.seconds,
        tuple(failed),
    )
    facts = {**asdict(result), "means": result.means(), "tracker_cmd": tracker_cmd}
    runs.mkdir(parents=True, exist_ok=True)
    blob = json.dumps(facts, indent=1, sort_keys=True, default=str, allow_nan=True) + "\n"
    atomic_write_bytes(runs / "suite.json", blob.encode())
    write_leaderboard(out_dir, rank_by)
    return result


def _suite_file_model() -> type[BaseModel]:
    """The checked part of a ``suite.json``: what the leaderboard and the suite page read
    (other fields pass through). Metric values are numbers (NaN allowed: no value)."""
    # Any: unpacked, a dict of field tuples could also fill create_model's __module__ etc.
    metrics: dict[str, Any] = dict.fromkeys(LEADERBOARD_METRICS, (float | None, None))
    row = create_model(
        "SuiteRow",
        __config__=ConfigDict(extra="allow", strict=True),
        scenario=(str, ...),
        status=(RowStatus, ...),
        **metrics,
    )
    return create_model(
        "SuiteFile",
        __config__=ConfigDict(extra="allow", strict=True),
        suite=(str, ...),
        label=(str, ...),
        tracker=(str | None, None),
        params=(dict[str, Any], {}),
        protocol=(str, ...),
        quick=(bool, ...),
        rows=(list[row], ...),
        failed=(list[str], []),
    )


def load_suite_runs(out_dir: Path) -> list[dict[str, Any]]:
    """Every ``runs/*/suite.json`` under ``out_dir`` (sorted by folder), each with its
    ``folder`` name added; one that is not a suite file raises `UserInputError` naming
    the file and the field."""
    model = _suite_file_model()
    found = []
    for path in sorted((out_dir / "runs").glob("*/suite.json")):
        try:
            facts = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise UserInputError(f"{path}: cannot read ({exc})") from None
        except RecursionError:
            raise UserInputError(f"{path}: JSON nested too deeply to be a suite file") from None
        if not isinstance(facts, dict):
            raise UserInputError(f"{path}: expected a JSON object, got {type(facts).__name__}")
        try:
            checked = model.model_validate(facts).model_dump()
        except ValidationError as e:
            problems = "; ".join(validation_lines(e))
            raise UserInputError(f"{path}: not a suite file: {problems}") from None
        checked["rows"] = [{k: v for k, v in r.items() if v is not None} for r in checked["rows"]]
        found.append({**checked, "folder": path.parent.name})
    return found


# ----------------------------------------------------------------------------- leaderboard


def _values(run: dict[str, Any], metric: str, scenarios: Sequence[str]) -> list[float]:
    by_name = {r["scenario"]: r for r in run["rows"] if r.get("status") == "ok"}
    return [
        float(by_name[s].get(metric, float("nan"))) if s in by_name else float("nan")
        for s in scenarios
    ]


def _check_rank_by(rank_by: str) -> None:
    if rank_by not in LEADERBOARD_METRICS:
        raise UserInputError(
            f"--rank-by {rank_by!r}: expected one of {', '.join(LEADERBOARD_METRICS)}"
        )


def leaderboard_tables(
    out_dir: Path, rank_by: str = "MOTA"
) -> list[tuple[tuple[str, str, bool], pd.DataFrame]]:
    """One ranked table per (suite, protocol, quick): a row per configuration with every
    `LEADERBOARD_METRICS` mean and interval, and the paired difference to the next row
    in ``rank_by`` (``tie`` when its interval holds 0). Runs of different protocols are
    never ranked together."""
    from mhbench.metrics.bootstrap import mean_interval, paired_difference

    _check_rank_by(rank_by)
    groups: dict[tuple[str, str, bool], list[dict[str, Any]]] = {}
    for run in load_suite_runs(out_dir):
        groups.setdefault((run["suite"], run["protocol"], bool(run["quick"])), []).append(run)
    higher = LEADERBOARD_METRICS[rank_by]
    tables = []
    for key, runs in sorted(groups.items()):
        scenarios = sorted({r["scenario"] for run in runs for r in run["rows"]})
        stats = []
        for run in runs:
            row: dict[str, Any] = {
                "configuration": run["label"],
                "tracker": run["tracker"],
                "protocol": run["protocol"],
                "suite": run["suite"],
                "scenarios": sum(r.get("status") == "ok" for r in run["rows"]),
                "failed": len(run["failed"]),
            }
            for metric in LEADERBOARD_METRICS:
                iv = mean_interval(_values(run, metric, scenarios))
                row[metric], row[f"{metric}_low"], row[f"{metric}_high"] = iv.mean, iv.low, iv.high
            stats.append((row, run))
        stats.sort(key=lambda rr: -rr[0][rank_by] if higher else rr[0][rank_by])
        for (row, run), nxt in zip(stats, [*stats[1:], None], strict=True):
            if nxt is None:
                row["vs_next"], row["vs_next_low"], row["vs_next_high"], row["tie_with_next"] = (
                    float("nan"), float("nan"), float("nan"), False
                )  # fmt: skip
                continue
            d = paired_difference(
                _values(run, rank_by, scenarios), _values(nxt[1], rank_by, scenarios)
            )
            i = d.interval
            row["vs_next"], row["vs_next_low"], row["vs_next_high"] = i.mean, i.low, i.high
            row["tie_with_next"] = d.tie
        table = pd.DataFrame([row for row, _ in stats])
        table.insert(0, "rank", _ranks(table["tie_with_next"].tolist()))
        tables.append((key, table))
    return tables


def _ranks(tie_with_next: list[bool]) -> list[int]:
    """1, 2, 2, 4, ...: a configuration tied with the one above shares its rank."""
    ranks: list[int] = []
    for i in range(len(tie_with_next)):
        ranks.append(ranks[-1] if i and tie_with_next[i - 1] else i + 1)
    return ranks


def _cell(row: pd.Series, metric: str) -> str:
    from mhbench.metrics.bootstrap import Interval

    iv = Interval(row[metric], row[f"{metric}_low"], row[f"{metric}_high"], 0, 0.95)
    return str(iv)


def write_leaderboard(out_dir: Path, rank_by: str = "MOTA") -> Path:
    """``leaderboard.md``, ``.csv`` and ``.json`` in ``out_dir`` from every suite run there;
    returns the Markdown file."""
    tables = leaderboard_tables(out_dir, rank_by)
    lines = [
        f"# Suite leaderboard (ranked by {rank_by}; mean over scenarios [95% bootstrap interval])",
        "",
    ]
    frames = []
    for (suite, protocol, quick), table in tables:
        preset = "quick" if quick else "full"
        lines += [f"## suite {suite}, protocol {protocol}, {preset} renders", ""]
        head = ["rank", "configuration", "scenarios", *LEADERBOARD_METRICS, f"{rank_by} vs next"]
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for _, row in table.iterrows():
            diff = (
                ""
                if pd.isna(row["vs_next"])
                else (
                    f"{row['vs_next']:+.3f} [{row['vs_next_low']:+.3f}, {row['vs_next_high']:+.3f}]"
                    + (" tie" if row["tie_with_next"] else "")
                )
            )
            failed = f" ({row['failed']} failed)" if row["failed"] else ""
            cells = [str(row["rank"]), f"`{row['configuration']}`", f"{row['scenarios']}{failed}"]
            cells += [_cell(row, m) for m in LEADERBOARD_METRICS] + [diff]
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
        frames.append(table.assign(quick=quick))
    md = out_dir / "leaderboard.md"
    atomic_write_bytes(md, ("\n".join(lines) + "\n").encode())
    combined = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    atomic_write_bytes(
        out_dir / "leaderboard.csv", combined.to_csv(index=False, lineterminator="\n").encode()
    )
    atomic_write_bytes(
        out_dir / "leaderboard.json",
        (combined.to_json(orient="records", indent=1) + "\n").encode(),
    )
    return md
