"""A parameter sweep: every combination of a grid of scene overrides, each run for several
seeds, then the comparison of all runs with one row per combination (mean and spread over the
seeds)::

    kazakami sweep fig9a --vary boundary.upwind.c_near=2,3 --vary boundary.upwind.v_min=0.5,1

Each run is an ordinary run folder `OUT/runs/NAME`, NAME like `c_near=2,v_min=0.5,seed=1`;
`OUT/sweep.json` records the scene and the inputs all runs share; `OUT/report` holds the
`kazakami compare` report with the sweep's table appended, and that table as `sweep.csv`.
Finished runs are reused and stopped ones resumed (`execute.run_plan`), so a second call with
more values or seeds runs only what is new.
"""

from __future__ import annotations

import csv
import itertools
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..analysis import compare_runs, write_report
from ..scene import SceneError, load_scene
from ..scene.loader import parse_override
from .execute import PlanResult, run_plan

MANIFEST = "sweep.json"
TABLE_FILE = "sweep.csv"
_OPEN, _CLOSE = "[{", "]}"


class SweepError(ValueError):
    """Bad sweep input (`--vary`, `--seeds`, `--reference`); the message names the flag or
    the folder, and what is valid."""


@dataclass(frozen=True)
class Axis:
    """One `--vary KEY=V1,V2,...`: a scene key and its values as written (TOML syntax)."""

    key: str
    values: tuple[str, ...]


def split_values(text: str) -> list[str]:
    """`1,2` -> ['1', '2']; commas inside [...], {...} or quotes do not split:
    `[5,0,0],[10,0,0]` -> ['[5,0,0]', '[10,0,0]']."""
    parts, depth, quote, start = [], 0, None, 0
    for i, ch in enumerate(text):
        if quote:
            quote = None if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch in _OPEN:
            depth += 1
        elif ch in _CLOSE:
            depth -= 1
            if depth < 0:
                raise ValueError(f"unmatched {ch!r}")
        elif ch == "," and depth == 0:
            parts.append(text[start:i].strip())
            start = i + 1
    if depth or quote:
        raise ValueError("unclosed " + (f"quote {quote}" if quote else "bracket"))
    return [*parts, text[start:].strip()]


def parse_vary(text: str) -> Axis:
    """`KEY=V1,V2,...` -> `Axis`; `SweepError` on bad input."""
    key, sep, values = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise SweepError(f"--vary {text!r}: expected KEY=V1,V2,... (a scene key as for --set, "
                         "e.g. boundary.upwind.c_near=2,3)")
    if key == "scene.seed":
        raise SweepError("--vary scene.seed: give --seeds N instead")
    try:
        items = split_values(values)
    except ValueError as exc:
        raise SweepError(f"--vary {text!r}: {exc}") from None
    if any(not v for v in items):
        raise SweepError(f"--vary {text!r}: an empty value (expected KEY=V1,V2,...)")
    repeated = sorted({v for v in items if items.count(v) > 1})
    if repeated:
        raise SweepError(f"--vary {key}: value {', '.join(repeated)} given twice")
    return Axis(key, tuple(items))


def _folder_text(value: str) -> str:
    """A value as it reads in a folder name: `[5, 0, 0]` -> `5_0_0`, `"paper"` -> `paper`."""
    return re.sub(r"[^\w.+-]+", "_", value).strip("_") or "_"


@dataclass(frozen=True)
class Sweep:
    scene: str  # a built-in name or a scene file, as for `kazakami run`
    axes: tuple[Axis, ...]
    seeds: tuple[int, ...]
    overrides: tuple[str, ...] = ()  # --set (and --duration) of every run
    resolution: float = 1.0
    name: str = "sweep"  # the scene's name: the default folder is sweeps/NAME

    @property
    def combinations(self) -> list[tuple[str, ...]]:
        """Every combination of the axes' values, in the order given (the last axis fastest)."""
        return list(itertools.product(*(a.values for a in self.axes)))

    def short_keys(self) -> list[str]:
        """Each axis by the last part of its key, or by its whole key where two would clash."""
        last = [a.key.rpartition(".")[2] for a in self.axes]
        return [s if last.count(s) == 1 else a.key for s, a in zip(last, self.axes)]

    def label(self, combination: tuple[str, ...]) -> str:
        return ",".join(f"{k}={_folder_text(v)}" for k, v in zip(self.short_keys(), combination))

    def run_name(self, combination: tuple[str, ...], seed: int) -> str:
        return ",".join(p for p in (self.label(combination), f"seed={seed}") if p)

    def scenes(self) -> dict[str, object]:
        """{run name: Scene} of the whole grid, each validated; `SweepError` names the value
        or combination that makes a bad scene, `SceneError` a bad base scene."""
        base = list(self.overrides)
        load_scene(self.scene, overrides=base, resolution=self.resolution)
        for axis in self.axes:
            for value in axis.values:
                _load(self, base + [f"{axis.key}={value}"], f"{axis.key}={value}")
        out = {}
        for combination in self.combinations:
            sets = [f"{a.key}={v}" for a, v in zip(self.axes, combination)]
            for seed in self.seeds:
                name = self.run_name(combination, seed)
                if name in out:
                    raise SweepError(f"--vary: two values give the run folder name {name!r}; "
                                     "write them differently")
                out[name] = _load(self, base + sets + [f"scene.seed={seed}"], ", ".join(sets))
        return out

    def manifest(self) -> dict:
        source = Path(self.scene)
        return {"scene": str(source.absolute()) if source.is_file() else self.scene,
                "resolution": float(self.resolution), "overrides": list(self.overrides),
                "grid": {a.key: list(a.values) for a in self.axes}, "seeds": list(self.seeds)}


def _load(sweep: Sweep, overrides: list[str], what: str):
    try:
        return load_scene(sweep.scene, overrides=overrides, resolution=sweep.resolution)
    except SceneError as exc:
        # the loader blames the flag that set a bad key; here that flag is the --vary itself
        problems = (p.removeprefix(f"--set {what}: ") for p in exc.problems)
        raise SweepError(f"--vary {what}: " + "; ".join(problems)) from None


def plan_sweep(scene: str, vary: list[str], *, seeds: int = 1, overrides=(),
               resolution: float = 1.0) -> Sweep:
    """The sweep of `--vary` texts over `seeds` seeds (the scene's seed and the next ones)."""
    axes = [parse_vary(v) for v in vary]
    paths = [tuple(parse_override(f"{a.key}=0")[0]) for a in axes]
    for i, path in enumerate(paths):
        if path in paths[:i]:
            raise SweepError(f"--vary {axes[i].key}: the key is varied twice; give all its "
                             "values in one --vary")
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise SweepError(f"--seeds: expected a whole number >= 1, got {seeds}")
    base = load_scene(scene, overrides=list(overrides), resolution=resolution).scene
    return Sweep(scene, tuple(axes), tuple(range(base.seed, base.seed + seeds)),
                 tuple(overrides), resolution, base.name)


def run_sweep(sweep: Sweep, out: Path, *, executor=None, progress: bool = True) -> PlanResult:
    """Run (or reuse) every run of the grid into `out/runs`; nothing is written when a scene
    is bad. A later call may change the grid and the seeds, not the shared inputs."""
    scenes = sweep.scenes()
    return run_plan(out, MANIFEST, sweep.manifest(), scenes, executor=executor,
                    progress=progress, fixed=("scene", "resolution", "overrides"))


# ----------------------------------------------------------------------------- the report
#: (column, heading, value of one run); discrepancy only with a reference outside the sweep.
METRICS = (
    ("backflow", "backflow", lambda r: r.averages["backflow"]),
    ("front_p90", "front p90", lambda r: r.averages["front_p90"]),
    ("front_p90_final", "front p90 (final)", lambda r: r.final["front_p90"]),
    ("air_along", "air drift along d", lambda r: r.averages["air_along"]),
    ("air_ratio", "air end / start",
     lambda r: r.counts["air_end"] / r.counts["air_start"] if r.counts["air_start"] else math.nan),
    ("discrepancy", "discrepancy", lambda r: r.averages["discrepancy"]),
    ("wall_time", "wall time (s)", lambda r: math.nan if r.wall_time is None else r.wall_time),
)


def _mean_sd(values: list[float]) -> tuple[float, float]:
    a = np.asarray(values, np.float64)
    return float(a.mean()), float(a.std(ddof=1)) if len(a) > 1 else math.nan


def _cell(mean: float, sd: float) -> str:
    if not math.isfinite(mean):
        return "–"
    return f"{mean:.3g}" + (f" ± {sd:.2g}" if math.isfinite(sd) else "")


def sweep_rows(sweep: Sweep, comparison, with_discrepancy: bool) -> list[dict]:
    """One dict per combination: its values by key, `seeds`, and `M_mean`, `M_sd` for each
    metric M of `METRICS` over the seeds (sd nan for one seed)."""
    runs = {r.label: r for r in comparison.runs}
    rows = []
    for combination in sweep.combinations:
        group = [runs[sweep.run_name(combination, s)] for s in sweep.seeds]
        row = {a.key: v for a, v in zip(sweep.axes, combination)}
        row["seeds"] = len(group)
        for column, _, value in METRICS:
            if column != "discrepancy" or with_discrepancy:
                row[f"{column}_mean"], row[f"{column}_sd"] = _mean_sd([value(r) for r in group])
        rows.append(row)
    return rows


def sweep_markdown(sweep: Sweep, rows: list[dict], reference: str | None, after: float) -> str:
    keys = [a.key for a in sweep.axes]
    metrics = [(c, h) for c, h, _ in METRICS if f"{c}_mean" in rows[0]]
    seeds = f"seeds {sweep.seeds[0]}–{sweep.seeds[-1]}" if len(sweep.seeds) > 1 else (
        f"seed {sweep.seeds[0]}, so no spread")
    lines = ["## The sweep: one row per combination", "",
             (f"Mean ± sample standard deviation over {seeds}; time averages over t >= "
              f"{after:g} s, as in the table above. "
              + (f"Discrepancy from {reference}." if reference else
                 "No discrepancy column: give --reference RUN to measure one.")), "",
             "| " + " | ".join([*keys, "seeds", *(h for _, h in metrics)]) + " |",
             "|" + "---|" * (len(keys) + 1 + len(metrics))]
    for row in rows:
        cells = [str(row[k]) for k in keys] + [str(row["seeds"])]
        cells += [_cell(row[f"{c}_mean"], row[f"{c}_sd"]) for c, _ in metrics]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines) + "\n"


def write_sweep_report(sweep: Sweep, result: PlanResult, out: Path, *,
                       reference: str | None = None, sheets: bool = True,
                       progress: bool = True) -> Path:
    """`kazakami compare` over the sweep's runs (and `reference`, a run folder, one of them or
    not, against which the discrepancy is measured) into `out`, with the sweep's table appended
    to `report.md` and written as `sweep.csv`; returns the path of `report.md`."""
    folders = list(result.folders)
    if reference and Path(reference).absolute() not in folders:
        folders.append(Path(reference))
    comparison = compare_runs(folders, reference=reference, progress=progress)
    report = Path(write_report(comparison, out, sheets=sheets, progress=progress))
    rows = sweep_rows(sweep, comparison, with_discrepancy=reference is not None)
    with open(report.parent / TABLE_FILE, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    ref = comparison.reference_run.label if reference else None
    with open(report, "a") as f:
        f.write("\n" + sweep_markdown(sweep, rows, ref, comparison.after))
    return report
