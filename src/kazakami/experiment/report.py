"""An experiment's report: the comparison of its runs (`kazakami.analysis`) and a section that
sets them against the paper's Table 1 and its claims (SPEC §8)."""

from __future__ import annotations

import math
from itertools import pairwise
from pathlib import Path

from ..analysis import compare_runs, write_report
from ..scene.paper import SETTING_NAMES, table1
from .plans import SETTING_LABELS, Experiment, setting_of

CLAIMS_FILE = "paper.md"
BY_DOMAIN_PLOT = "by_domain.png"


def write_experiment_report(plan: Experiment, folders: list[Path], out: Path, *,
                            resolution: float = 1.0, sheets: bool = True,
                            progress: bool = True) -> Path:
    """Compare the runs of `plan` (reference `plan.reference`), write the report into `out`
    and add the section against the paper; returns the path of `report.md`."""
    names = [Path(f).name for f in folders]
    result = compare_runs(folders, reference=folders[names.index(plan.reference)],
                          labels=names, progress=progress)
    report = Path(write_report(result, out, sheets=sheets))
    if report.is_dir():
        report = report / "report.md"
    own = own_largest_discrepancy(plan, folders, progress) if len(plan.domains) > 1 else None
    claims = claims_markdown(plan, result, resolution, own)
    if len(plan.domains) > 1:
        plot_by_domain(plan, result, report.parent / BY_DOMAIN_PLOT)
        claims += f"\n![the averages against the domain length]({BY_DOMAIN_PLOT})\n"
    (report.parent / CLAIMS_FILE).write_text(claims)
    with open(report, "a") as f:
        f.write("\n" + claims)
    return report


def own_largest_discrepancy(plan: Experiment, folders: list[Path], progress: bool) -> dict:
    """{setting: {run: D}}: each run against the largest domain of its own setting. A setting
    whose result does not depend on the domain scores near 0 in every domain."""
    by_name = {Path(f).name: Path(f) for f in folders}
    out = {}
    for setting in SETTING_LABELS:
        names = [n for n in plan.runs if setting_of(n) == setting and n in by_name]
        if len(names) < 2:
            continue
        result = compare_runs([by_name[n] for n in names], reference=by_name[names[-1]],
                              labels=names, progress=progress)
        out[setting] = {r.label: r.averages["discrepancy"] for r in result.runs}
    return out


def _fmt(v, spec=".3f") -> str:
    return "–" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)


def claims_markdown(plan: Experiment, result, resolution: float, own: dict | None = None) -> str:
    """Markdown: each run beside its Table 1 row, then the figure's claims in numbers, then
    (with `own`) each setting against its own largest domain."""
    rows = {r["scene"]: r for r in table1()}
    runs = {r.label: r for r in result.runs}
    lines = [f"## Against the paper ({plan.description})", ""]
    if resolution != 1.0:
        lines += [(f"These runs are at resolution {resolution:g}: about {resolution ** 3:.3g} of "
                   "the paper's particles each (counts are not comparable one to one; ratios "
                   "are). Their seconds were measured on this machine; the paper's on a "
                   "4-core Core i7 3.5 GHz."), ""]
    lines += [("| run | setting | air + wall (ours) | air + wall (paper) | steps (ours / paper) "
               "| s/step (ours / paper) | discrepancy | backflow | front p90 (final) "
               "| air drift along d |"), "|" + "---|" * 10]
    for label, r in runs.items():
        paper = rows.get(label)
        ours_n = r.counts["air_start"] + r.counts["wall_start"]
        paper_n = f"{paper['air'] + paper['wall']:,}" if paper else "–"
        lines.append(
            f"| {label} | {SETTING_LABELS[setting_of(label)]} | {ours_n:,} | {paper_n} "
            f"| {r.steps if r.steps is not None else '–'} / {paper['steps'] if paper else '–'} "
            f"| {_fmt(r.seconds_per_step, '.3g')} / {paper['seconds_per_step'] if paper else '–'} "
            f"| {_fmt(r.averages['discrepancy'])} | {_fmt(r.averages['backflow'])} "
            f"| {_fmt(r.final['front_p90'], '.2f')} | {_fmt(r.averages['air_along'], '.3g')} |")
    lines.append("")
    if plan.name == "fig9":
        lines += _fig9_claims(runs)
    if own:
        lines += _own_largest_table(plan, own)
    return "\n".join(lines) + "\n"


def _own_largest_table(plan: Experiment, own: dict) -> list[str]:
    sizes = list(plan.domains)
    out = ["### Each setting against its own largest domain", "",
           ("Discrepancy of each domain from the largest domain *of the same setting*: how much "
            "a setting's result still depends on the size of the domain."), "",
           "| setting | " + " | ".join(sizes) + " |", "|---|" + "---|" * len(sizes)]
    for setting, values in own.items():
        cells = [_fmt(values.get(d if setting == "kazakami" else f"{d}-{setting}"))
                 for d in sizes]
        out.append(f"| {SETTING_LABELS[setting]} | " + " | ".join(cells) + " |")
    out.append("")
    return out


def _fig9_claims(runs: dict) -> list[str]:
    def d(name):
        r = runs.get(name)
        return r.averages["discrepancy"] if r is not None else float("nan")

    def n(name):
        r = runs[name]
        return r.counts["air_start"] + r.counts["wall_start"]

    def wall(name):
        return runs[name].wall_time or float("nan")

    out = ["### The claims of Fig. 9, in numbers", ""]
    a_up, a_in, a_per, a_kz = d("fig9a-upwind"), d("fig9a-inflow"), d("fig9a-periodic"), d("fig9a")
    better = a_up < a_in and a_up < a_per
    out.append(f"- **Does upwind (a) match the reference better than fixed inflow (a) and periodic "
               f"(a)?** {'Yes' if better else 'No'}: discrepancy {_fmt(a_up)} against "
               f"{_fmt(a_in)} and {_fmt(a_per)} (kazakami's defaults in (a): {_fmt(a_kz)}; "
               f"reference fig9d-inflow).")
    for setting in ("inflow", "periodic"):
        series = [d(f"fig9{s}-{setting}") for s in "abcd"]
        shrinks = all(x > y for x, y in pairwise(series))
        shown = ", ".join(f"({s}) {_fmt(v)}" for s, v in zip("abcd", series))
        out.append(f"- **Does the discrepancy of {SETTING_LABELS[setting]} shrink as the domain "
                   f"grows?** {'Yes' if shrinks else 'Not monotonically'}: {shown}"
                   + (" ((d) is the reference itself)." if setting == "inflow" else "."))
    fewer = 1.0 - n("fig9a-upwind") / n("fig9d-inflow")
    out.append(f"- **Particles**: upwind (a) uses {100 * fewer:.1f}% fewer particles than (d) "
               "(paper: 37.6%).")
    # Table 1's own times: 3,456.065 s and 3,264.274 s against 1,599.570 s (the paper's text
    # says "about 1.86x and 1.96x", which its table does not give)
    for setting, paper in (("inflow", 2.16), ("periodic", 2.04)):
        ratio = wall(f"fig9d-{setting}") / wall("fig9a-upwind")
        out.append(f"- **Time**: {SETTING_LABELS[setting]} (d) took {ratio:.2f}x the time of "
                   f"upwind (a) ({wall(f'fig9d-{setting}'):.3g} s against "
                   f"{wall('fig9a-upwind'):.3g} s; paper: {paper}x).")
    out.append("")
    return out


def plot_by_domain(plan: Experiment, result, path: Path) -> Path:
    """Discrepancy, backflow and final flame front (p90) against the domain length, one line
    per setting: the figure's argument in one picture."""
    from matplotlib.figure import Figure  # heavy: loaded only to draw the plot

    runs = {r.label: r for r in result.runs}
    fig = Figure(figsize=(10.0, 3.3), dpi=110, layout="constrained")
    axes = fig.subplots(1, 3)
    panels = (("discrepancy", "discrepancy from " + plan.reference, lambda r: r.averages),
              ("backflow", "backflow index", lambda r: r.averages),
              ("front_p90", "flame front p90 at the end", lambda r: r.final))
    for ax, (key, title, table) in zip(axes, panels):
        for setting in (*SETTING_NAMES, "kazakami"):
            names = [d if setting == "kazakami" else f"{d}-{setting}" for d in plan.domains]
            present = [n for n in names if n in runs]
            lengths = [float(runs[n].domain_size[0]) for n in present]
            ax.plot(lengths, [table(runs[n])[key] for n in present], "o-",
                    label=SETTING_LABELS[setting])
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("domain length along x")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.savefig(path)
    return path
