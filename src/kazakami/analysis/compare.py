"""All metrics for a list of runs -> a :class:`Comparison` (and its JSON / CSV dumps).

Every run is measured over the same region, the intersection of the runs' boxes, so that a
larger domain is not credited with flames a smaller one could not hold. The boxes all start at
the origin (``align="origin"``), or each run is translated so that its first explosion sits on
the first listed run's (``align="explosion"``: a far-boundary reference domain that extends on
every side of the source); positions are then in the first run's coordinates. Each frame file is
read once: the reference run goes first and keeps its voxel fields (sparse), every other
run is compared with them frame by frame as it is read.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..io.frames import FLAMES_ONLY, has_air
from ..progress import progress_bar
from ..size_guard import check_memory
from . import metrics as m
from .errors import AnalysisError
from .runs import Run, read_fields, read_run

FRAME_FIELDS = ("position", "velocity", "temperature", "kind", "pending", "time")
FRONT_PERCENTILE = 90.0
ALIGNS = ("origin", "explosion")  # how the runs' boxes are laid over each other


# ----------------------------------------------------------------------------- one frame
@dataclass
class FrameMeasure:
    """The metrics of one frame, and the flame temperature-excess field for the discrepancy."""

    time: float
    backflow: float
    front_mean: float
    front_p90: float
    air_velocity: np.ndarray  # (3,); nan in a frame without the air
    n_flame: int  # flames in the region
    n_air: float  # air in the region, pending excluded; nan in a frame without the air
    counts: dict  # whole box: n_air (not pending), n_flame, n_wall, n_pending
    field: np.ndarray  # flat voxel field F over the region
    has_air: bool = True  # False for a flames-only frame ([output] air_every)


BYTES_PER_VOXEL = 32  # float64 fields of the reference and of a run, and their difference


def measure_frame(frame: dict, upper, direction, ambient: float, voxel: float, *,
                  lower=0.0, shift=(0.0, 0.0, 0.0)) -> FrameMeasure:
    """Measure one frame (a dict with the ``FRAME_FIELDS``) in the region [``lower``, ``upper``].

    Positions are first translated by ``shift`` (the run's offset into the coordinates the
    region is given in); the flame front is then p . d in those coordinates. A flames-only
    frame measures the flames; its air metrics are nan (time averages skip them).
    """
    with_air = has_air(frame)
    kind, pending = frame["kind"], np.asarray(frame["pending"], bool)
    position, velocity = frame["position"], frame["velocity"]
    if np.any(shift):  # no copy (and the same float32 values) when not aligned
        position = position + np.asarray(shift, np.float64)
    flames, air = m.groups(kind, pending, position, upper, lower)
    front_mean, front_p90 = m.flame_front(position[flames], direction, FRONT_PERCENTILE)
    counts = {
        "n_air": int(np.count_nonzero((kind == m.KIND_AIR) & ~pending)),
        "n_flame": int(np.count_nonzero(kind == m.KIND_FLAME)),
        "n_wall": int(np.count_nonzero(kind == m.KIND_WALL)),
        "n_pending": int(np.count_nonzero(pending)),
    }
    return FrameMeasure(
        time=float(frame["time"]),
        backflow=m.backflow_index(velocity[flames], direction),
        front_mean=front_mean,
        front_p90=front_p90,
        air_velocity=m.mean_velocity(velocity[air]) if with_air else np.full(3, np.nan),
        n_flame=int(np.count_nonzero(flames)),
        n_air=int(np.count_nonzero(air)) if with_air else float("nan"),
        counts=counts,
        field=m.temperature_field(position[flames], frame["temperature"][flames], ambient,
                                  upper, voxel, lower),
        has_air=with_air,
    )


# ----------------------------------------------------------------------------- results
@dataclass
class Series:
    """Per-frame values of one run (nan where a metric is undefined)."""

    frame: np.ndarray
    time: np.ndarray
    backflow: np.ndarray
    front_mean: np.ndarray
    front_p90: np.ndarray
    air_velocity: np.ndarray  # (n, 3)
    air_along: np.ndarray  # u . d
    air_speed: np.ndarray  # |u|
    discrepancy: np.ndarray  # nan on frames the reference lacks
    n_flame: np.ndarray  # flames in the region
    n_air: np.ndarray  # air in the region; nan in frames without the air


@dataclass
class RunMetrics:
    label: str
    path: Path
    name: str
    fps: float
    finished: bool
    domain_size: np.ndarray
    shift: np.ndarray  # added to the run's positions: 0, or e_first - e_i with align explosion
    direction: np.ndarray
    counts: dict  # air_start, wall_start, flame_start, air_end, flame_end, wall_end, pending_end
    steps: int | None
    wall_time: float | None
    seconds_per_step: float | None
    series: Series
    averages: dict  # time averages over t >= after
    final: dict  # values at the run's last frame (n_flame: flames left in the region)
    is_reference: bool = False


@dataclass
class Comparison:
    """The result of :func:`compare_runs`."""

    runs: list[RunMetrics]
    reference: int  # index into runs
    after: float
    voxel: float
    direction: str | None  # the override, None when each run's explosions decide
    region: np.ndarray  # far corner U of the common region [lower, U]
    warnings: list[str] = field(default_factory=list)
    reference_rule: str = "largest domain volume"  # or "--reference"
    align: str = "origin"  # or "explosion": see ALIGNS
    region_lower: np.ndarray = field(default_factory=lambda: np.zeros(3))  # near corner

    @property
    def reference_run(self) -> RunMetrics:
        return self.runs[self.reference]

    def summary_rows(self) -> list[dict]:
        """One flat dict per run: the table of the report and of metrics.csv."""
        return [_summary_row(r) for r in self.runs]

    def to_dict(self) -> dict:
        """Everything, per-frame series included, as JSON-ready values (nan -> None)."""
        return _jsonable({
            "reference": self.reference_run.label,
            "reference_rule": self.reference_rule,
            "settings": {
                "after": self.after,
                "voxel": self.voxel,
                "direction": self.direction or "explosions",
                "align": self.align,
                "common_region": self.region,
                "common_region_lower": self.region_lower,
                "front_percentile": FRONT_PERCENTILE,
            },
            "warnings": self.warnings,
            "runs": [_run_dict(r) for r in self.runs],
        })


SUMMARY_COLUMNS = (
    "label", "path", "reference", "domain_x", "domain_y", "domain_z", "air_start",
    "wall_start", "flame_end", "air_end", "steps", "wall_time", "seconds_per_step",
    "backflow_avg", "front_mean_avg", "front_p90_avg", "front_mean_final", "front_p90_final",
    "flames_final", "air_along_avg", "air_speed_avg", "discrepancy_avg", "direction",
)


def _summary_row(r: RunMetrics) -> dict:
    a, f = r.averages, r.final
    return {
        "label": r.label, "path": str(r.path), "reference": r.is_reference,
        "domain_x": float(r.domain_size[0]), "domain_y": float(r.domain_size[1]),
        "domain_z": float(r.domain_size[2]),
        "air_start": r.counts["air_start"], "wall_start": r.counts["wall_start"],
        "flame_end": r.counts["flame_end"], "air_end": r.counts["air_end"],
        "steps": r.steps, "wall_time": r.wall_time, "seconds_per_step": r.seconds_per_step,
        "backflow_avg": a["backflow"], "front_mean_avg": a["front_mean"],
        "front_p90_avg": a["front_p90"], "front_mean_final": f["front_mean"],
        "front_p90_final": f["front_p90"], "flames_final": f["n_flame"],
        "air_along_avg": a["air_along"], "air_speed_avg": a["air_speed"],
        "discrepancy_avg": a["discrepancy"],
        "direction": " ".join(f"{v:.3g}" for v in r.direction),
    }


def _run_dict(r: RunMetrics) -> dict:
    s = r.series
    return {
        "label": r.label, "path": str(r.path), "name": r.name, "fps": r.fps,
        "finished": r.finished, "reference": r.is_reference, "domain_size": r.domain_size,
        "shift": r.shift, "direction": r.direction, "counts": r.counts, "steps": r.steps,
        "wall_time": r.wall_time, "seconds_per_step": r.seconds_per_step,
        "averages": r.averages, "final": r.final,
        "series": {name: getattr(s, name) for name in Series.__dataclass_fields__},
    }


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.generic,)):
        return _jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None  # JSON has no nan
    if isinstance(value, Path):
        return str(value)
    return value


def write_json(result: Comparison, path) -> Path:
    """``metrics.json``: indented, but each per-frame series on one line (it stays readable
    for runs of hundreds of frames)."""
    data = result.to_dict()
    series_text = {}
    for i, run in enumerate(data["runs"]):
        for name, values in run["series"].items():
            key = f"@series-{i}-{name}@"
            series_text[f'"{key}"'] = json.dumps(values)
            run["series"][name] = key
    text = json.dumps(data, indent=1)
    for key, values in series_text.items():
        text = text.replace(key, values)
    path = Path(path)
    path.write_text(text + "\n")
    return path


def write_csv(result: Comparison, path) -> Path:
    path = Path(path)
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=SUMMARY_COLUMNS)
        writer.writeheader()
        for row in result.summary_rows():
            writer.writerow({k: "" if v is None else v for k, v in row.items()})
    return path


# ----------------------------------------------------------------------------- comparing
def _labels_for(paths: list[Path], labels) -> list[str]:
    if labels is not None:
        labels = [str(v).strip() for v in labels]
        if len(labels) != len(paths):
            raise AnalysisError(f"--labels gives {len(labels)} labels for {len(paths)} runs")
        if len(set(labels)) != len(labels):
            raise AnalysisError(f"--labels repeats a label: {', '.join(labels)}")
        return labels
    names = [p.resolve().name for p in paths]
    # the folder name unless two runs share it; then the path as given tells them apart
    out = [n if names.count(n) == 1 else str(p) for n, p in zip(names, paths)]
    return [f"{v} ({i + 1})" if out.count(v) > 1 else v for i, v in enumerate(out)]


def _reference_index(spec, runs: list[Run]) -> int:
    if spec is None:
        volumes = [float(np.prod(r.domain_size)) for r in runs]
        return int(np.argmax(volumes))  # argmax keeps the first of equal volumes
    if isinstance(spec, int) and not isinstance(spec, bool) and 0 <= spec < len(runs):
        return spec
    text = str(spec)
    target = Path(text).resolve()
    for i, r in enumerate(runs):
        if r.path.resolve() == target:
            return i
    for i, r in enumerate(runs):
        if r.label == text:
            return i
    raise AnalysisError(f"--reference {text}: not one of the compared runs (give its folder "
                        f"or label: {', '.join(r.label for r in runs)})")


def _check_fps(runs: list[Run]) -> None:
    first = runs[0]
    for r in runs[1:]:
        if not math.isclose(r.fps, first.fps, rel_tol=1e-9):
            raise AnalysisError(
                f"runs have different fps: {first.path} at {first.fps:g}, {r.path} at "
                f"{r.fps:g}; frames are matched by number, so compared runs need the same fps")


def _direction_of(run: Run, override) -> np.ndarray:
    if override is not None:
        return m.parse_direction(override)
    if not run.explosions:
        return m.UP.copy()
    return m.explosion_direction([e.count for e in run.explosions],
                                 [e.velocity for e in run.explosions])


def _shifts(runs: list[Run], align: str) -> np.ndarray:
    """(n, 3) translations of the runs: 0 for ``"origin"``; for ``"explosion"``
    e_first - e_i, e_i the centre of run i's first ``[[explosion]]``."""
    if align == "origin":
        return np.zeros((len(runs), 3))
    centres = []
    for r in runs:
        if not r.explosions or r.explosions[0].position is None:
            raise AnalysisError(f"run {r.path} has no [[explosion]] with a position in its "
                                "scene.toml: --align explosion has nothing to align it on")
        centres.append(r.explosions[0].position)
    centres = np.asarray(centres, np.float64)
    return centres[0] - centres


def _direction_label(direction) -> str | None:
    if direction is None or isinstance(direction, str):
        return direction
    return ",".join(f"{v:.4g}" for v in m.parse_direction(direction))


def _measure_run(run: Run, lower, upper, shift, direction, voxel, reference_fields: dict | None,
                 bar):
    """Series of one run over [``lower``, ``upper``], its positions translated by ``shift``;
    with ``reference_fields`` None, this run is the reference and its fields are returned
    (sparse: indices and values of the non-zero voxels)."""
    rows, own_fields = [], {}
    first_counts = last_counts = last_air_counts = None
    for number, path in run.frames:
        frame = read_fields(path, FRAME_FIELDS, optional=(FLAMES_ONLY,))
        meas = measure_frame(frame, upper, direction, run.air_temperature, voxel, lower=lower,
                             shift=shift)
        if reference_fields is None:
            nonzero = np.flatnonzero(meas.field)
            own_fields[number] = (nonzero, meas.field[nonzero])
            d = 0.0  # the reference against itself
        elif number in reference_fields:
            ref = np.zeros_like(meas.field)
            idx, vals = reference_fields[number]
            ref[idx] = vals
            d = m.discrepancy(meas.field, ref)
        else:
            d = float("nan")
        if first_counts is None:
            first_counts = meas.counts
        last_counts = meas.counts
        if meas.has_air:
            last_air_counts = meas.counts
        rows.append((number, meas.time, meas.backflow, meas.front_mean, meas.front_p90,
                     meas.air_velocity, d, meas.n_flame, meas.n_air))
        bar.update(1)
    cols = list(zip(*rows))
    air_velocity = np.array(cols[5], np.float64).reshape(-1, 3)
    series = Series(
        frame=np.array(cols[0], np.int64), time=np.array(cols[1]), backflow=np.array(cols[2]),
        front_mean=np.array(cols[3]), front_p90=np.array(cols[4]), air_velocity=air_velocity,
        air_along=air_velocity @ direction, air_speed=np.linalg.norm(air_velocity, axis=1),
        discrepancy=np.array(cols[6]), n_flame=np.array(cols[7], np.int64),
        n_air=np.array(cols[8], np.float64),
    )
    counts = {
        "air_start": first_counts["n_air"], "wall_start": first_counts["n_wall"],
        "flame_start": first_counts["n_flame"], "air_end": last_air_counts["n_air"],
        "flame_end": last_counts["n_flame"], "wall_end": last_air_counts["n_wall"],
        "pending_end": last_air_counts["n_pending"],
    }
    return series, counts, own_fields


def _metrics_of(run: Run, series: Series, counts: dict, shift, direction,
                after: float) -> RunMetrics:
    def avg(values):
        return m.time_average(series.time, values, after)

    steps, wall = run.steps, run.wall_time
    return RunMetrics(
        label=run.label, path=run.path, name=run.name, fps=run.fps, finished=run.finished,
        domain_size=run.domain_size, shift=shift, direction=direction, counts=counts,
        steps=steps, wall_time=wall,
        seconds_per_step=wall / steps if steps and wall is not None else None, series=series,
        averages={
            "backflow": avg(series.backflow), "front_mean": avg(series.front_mean),
            "front_p90": avg(series.front_p90), "air_along": avg(series.air_along),
            "air_speed": avg(series.air_speed), "discrepancy": avg(series.discrepancy),
        },
        final={
            "time": float(series.time[-1]), "backflow": float(series.backflow[-1]),
            "front_mean": float(series.front_mean[-1]), "front_p90": float(series.front_p90[-1]),
            "air_along": float(series.air_along[-1]), "air_speed": float(series.air_speed[-1]),
            "discrepancy": float(series.discrepancy[-1]),
            "n_flame": int(series.n_flame[-1]),
        },
    )


def compare_runs(runs, reference=None, after: float = 0.5, voxel: float = 1.0, direction=None,
                 *, labels=None, allow_unfinished: bool = False, progress: bool = False,
                 align: str = "origin") -> Comparison:
    """Compute every metric for the run folders ``runs``.

    Parameters
    ----------
    runs : run folders (paths), in the order of the report.
    reference : folder or label of the reference run; default the largest domain volume
        (the first of equal ones).
    after : time averages use the frames with t >= after (seconds).
    voxel : side of the cubic voxels of the discrepancy field (length units).
    direction : ``"x+"``, ``"y-"``, ... or a 3-vector; default each run's explosions.
    labels : names of the runs in the report (default their folder names).
    allow_unfinished : accept runs without summary.json or that were interrupted.
    progress : show a progress bar over frames (only on a terminal).
    align : ``"origin"``: every box is [0, L_i]. ``"explosion"``: run i is translated by
        e_first - e_i (centres of the first explosions, e_first the first listed run's), so
        positions, the common region and the flame front are in the first run's coordinates.

    Raises
    ------
    AnalysisError
        Bad input; the message names the folder or setting. Nothing is written.
    """
    paths = [Path(p) for p in runs]
    if not paths:
        raise AnalysisError("no runs to compare")
    if not (isinstance(voxel, (int, float)) and voxel > 0 and math.isfinite(voxel)):
        raise AnalysisError(f"--voxel must be a positive length, got {voxel}")
    if not math.isfinite(after):
        raise AnalysisError(f"--after must be a number of seconds, got {after}")
    if align not in ALIGNS:
        raise AnalysisError(f"--align must be one of {', '.join(ALIGNS)}, got {align!r}")
    if direction is not None:
        try:
            m.parse_direction(direction)
        except ValueError as exc:
            raise AnalysisError(f"--direction: {exc}") from None
    names = _labels_for(paths, labels)
    loaded = [read_run(p, label, allow_unfinished) for p, label in zip(paths, names)]
    _check_fps(loaded)
    ref = _reference_index(reference, loaded)
    shifts = _shifts(loaded, align)
    lower, region = m.common_box([r.domain_size for r in loaded], shifts)
    if np.any(lower >= region):
        raise AnalysisError(f"--align {align}: the runs' boxes share no region (near corner "
                            f"{lower.tolist()}, far corner {region.tolist()})")
    extent = region - lower
    voxels = math.prod(max(1.0, float(u) / voxel) for u in extent)  # floats: inf, no warning
    check_memory(voxels * BYTES_PER_VOXEL,
                 f"--voxel {voxel:g}: a discrepancy grid of {voxels:.3g} voxels", override=None)
    directions = [_direction_of(r, direction) for r in loaded]

    warnings = [f"run {r.path} is unfinished: its last frame is not the end of the scene"
                for r in loaded if not r.finished]
    if any(not np.allclose(d, directions[0]) for d in directions):
        warnings.append("the runs' explosions point in different directions: each run's "
                        "backflow and flame front use its own d (see metrics.json)")

    order = [ref] + [i for i in range(len(loaded)) if i != ref]
    measured: dict[int, tuple] = {}
    reference_fields = None
    total = sum(len(r.frames) for r in loaded)
    with progress_bar(total=total, unit="frame", desc="compare",
                      disable=None if progress else True) as bar:
        for i in order:
            series, counts, own = _measure_run(loaded[i], lower, region, shifts[i],
                                               directions[i], voxel, reference_fields, bar)
            if reference_fields is None:
                reference_fields = own
            measured[i] = (series, counts)

    results = []
    for i, run in enumerate(loaded):
        series, counts = measured[i]
        rm = _metrics_of(run, series, counts, shifts[i], directions[i], after)
        rm.is_reference = i == ref
        results.append(rm)
        if not np.any(series.time >= after - 1e-9):
            warnings.append(f"run {run.path} has no frame at t >= {after:g} s (last at "
                            f"{series.time[-1]:g} s): its time averages are undefined")
        if not np.any(np.isfinite(series.discrepancy)):
            warnings.append(f"run {run.path} shares no frame number with the reference "
                            f"{loaded[ref].path}: no discrepancy")
    return Comparison(runs=results, reference=ref, after=float(after), voxel=float(voxel),
                      direction=_direction_label(direction),
                      region=region, warnings=warnings,
                      reference_rule=("largest domain volume" if reference is None
                                      else "--reference"),
                      align=align, region_lower=lower)
