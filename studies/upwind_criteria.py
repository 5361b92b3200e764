"""Issue 13's criteria table: groups of seeds against a far-boundary reference, with the noise
floor beside every figure.

Every run is measured by `kazakami compare --align explosion` over the region common to all of
them (the smallest domain), with the first reference run as the discrepancy's reference. A
group is the seeds of one run (one scene, one rule); its figure is the mean over its seeds and
its spread the largest minus the smallest. The **noise floor** of a metric is the largest
spread of any group with two seeds or more; for the discrepancy it is the largest mean
discrepancy between a group's seeds and its first seed, measured over the same region. A group
**agrees** with the reference on a metric when their means differ by at most the floor.

    python studies/upwind_criteria.py --reference far9-s1 \\
        --group default=def9a-s1,def9a-s2,def9a-s3 --group paper=pap9a-s1,pap9a-s2,pap9a-s3

Backs docs/upwind.md, "How the default measures", and docs/history/upwind.md, "Which rule wins
(issue 13)".
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from kazakami.analysis import compare_runs

METRICS = (  # (summary column, what the table calls it)
    ("front_p90_final", "front p90 at the end"),
    ("front_p90_avg", "front p90, average"),
    ("flames_final", "flames left in the region at the end"),
    ("backflow_avg", "backflow"),
    ("air_along_avg", "air drift along d"),
    ("discrepancy_avg", "discrepancy from the reference"),
)


def parse_group(text: str) -> tuple[str, list[Path]]:
    label, sep, runs = text.partition("=")
    if not sep or not label or not runs:
        raise argparse.ArgumentTypeError(f"--group {text!r}: expected LABEL=RUN,RUN,...")
    return label, [Path(r) for r in runs.split(",") if r]


def rows_of(runs: list[Path], reference: Path, labels: list[str]) -> dict[str, dict]:
    """Summary rows by label of `runs`, aligned at their explosions, against `reference`."""
    result = compare_runs(runs, reference=str(reference), labels=labels, align="explosion")
    return {row["label"]: row for row in result.summary_rows()}


def criteria(reference: list[Path], groups: dict[str, list[Path]]) -> dict:
    everything = {"reference": reference, **groups}
    runs = [p for paths in everything.values() for p in paths]
    labels = [f"{g}:{i}" for g, paths in everything.items() for i in range(len(paths))]
    rows = rows_of(runs, reference[0], labels)
    smallest = min(runs, key=lambda p: json.loads((p / "summary.json").read_text())
                   ["n_air_init"])  # the region-setting run
    table: dict[str, dict] = {}
    for group, paths in everything.items():
        values = {col: [float(rows[f"{group}:{i}"][col]) for i in range(len(paths))]
                  for col, _ in METRICS}
        seeds = {"mean": {c: float(np.mean(v)) for c, v in values.items()},
                 "spread": {c: float(np.ptp(v)) if len(v) > 1 else math.nan
                            for c, v in values.items()},
                 "values": values}
        if len(paths) > 1:  # the seeds against the group's first, over the same region
            extra = [smallest] if smallest not in paths else []
            own = rows_of(paths + extra, paths[0],
                          [f"s{i}" for i in range(len(paths))] + ["region"] * len(extra))
            seeds["seed_discrepancy"] = float(np.mean(
                [own[f"s{i}"]["discrepancy_avg"] for i in range(1, len(paths))]))
        if group == "reference":  # its discrepancy from itself is 0: show its seeds'
            seeds["mean"]["discrepancy_avg"] = seeds.get("seed_discrepancy", math.nan)
        table[group] = seeds
    floor = {c: max((g["spread"][c] for g in table.values() if not math.isnan(g["spread"][c])),
                    default=math.nan) for c, _ in METRICS}
    floor["discrepancy_avg"] = max((g["seed_discrepancy"] for g in table.values()
                                    if "seed_discrepancy" in g), default=math.nan)
    ref = table["reference"]["mean"]
    agrees = {g: {c: bool(abs(table[g]["mean"][c] - ref[c]) <= floor[c]) for c, _ in METRICS
                  if c != "discrepancy_avg"} for g in groups}
    for g in groups:  # the reference's discrepancy from itself is 0: compare with the floor
        agrees[g]["discrepancy_avg"] = bool(table[g]["mean"]["discrepancy_avg"]
                                            <= floor["discrepancy_avg"])
    return {"groups": table, "floor": floor, "agrees": agrees,
            "runs": {g: [str(p) for p in paths] for g, paths in everything.items()}}


def markdown(result: dict) -> str:
    names = list(result["groups"])
    head = ["metric"] + [f"{g} ({len(result['runs'][g])})" for g in names] + ["noise floor"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for col, title in METRICS:
        cells = [title]
        for g in names:
            mean, spread = result["groups"][g]["mean"][col], result["groups"][g]["spread"][col]
            text = f"{mean:.3g}" + ("" if math.isnan(spread) or col == "discrepancy_avg"
                                    else f" ± {spread / 2:.2g}")
            if g in result["agrees"]:
                text += " ✓" if result["agrees"][g][col] else " ✗"
            cells.append(text)
        cells.append(f"{result['floor'][col]:.3g}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--reference", nargs="+", type=Path, required=True, metavar="RUN",
                    help="the far-boundary reference's runs (seeds)")
    ap.add_argument("--group", action="append", type=parse_group, required=True,
                    metavar="LABEL=RUN,RUN,...", help="the seeds of one run to judge")
    ap.add_argument("--json", type=Path, help="also write the figures here")
    args = ap.parse_args(argv)
    result = criteria(args.reference, dict(args.group))
    print(markdown(result))
    print("\nmean ± half the spread over seeds; ✓ within the noise floor of the reference "
          "(discrepancy: at most the floor between seeds; the reference's own cell is its "
          "seeds' discrepancy from its first)")
    if args.json:
        args.json.write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
