"""What each experiment runs: the paper's runs of a figure (its three settings, literally) and,
beside each domain, kazakami's defaults as a fourth setting (SPEC §8)."""

from __future__ import annotations

from dataclasses import dataclass

from ..scene.paper import SETTING_NAMES

#: Row labels of the settings in reports: the paper's three, then kazakami's defaults.
SETTING_LABELS = {"inflow": "fixed inflow", "periodic": "periodic", "upwind": "upwind (paper)",
                  "kazakami": "kazakami defaults"}


@dataclass(frozen=True)
class Experiment:
    name: str
    description: str
    domains: tuple[str, ...]  # built-in scenes, smallest first
    reference: str  # the run the others are compared with

    @property
    def runs(self) -> list[str]:
        """Scene names, domain by domain: `D-inflow`, `D-periodic`, `D-upwind`, then `D`."""
        return [n for d in self.domains for n in (*(f"{d}-{s}" for s in SETTING_NAMES), d)]


def setting_of(run: str) -> str:
    """`"inflow"`, `"periodic"`, `"upwind"` or `"kazakami"` for a run name of a plan."""
    suffix = run.rpartition("-")[2]
    return suffix if "-" in run and suffix in SETTING_NAMES else "kazakami"


EXPERIMENTS = {
    "fig9": Experiment(
        "fig9", "Fig. 9: a lateral explosion toward x+ in four domain lengths (a)-(d)",
        ("fig9a", "fig9b", "fig9c", "fig9d"), reference="fig9d-inflow"),
    "fig8": Experiment(
        "fig8", "Fig. 8: one upward explosion; the settings should look alike",
        ("fig8",), reference="fig8-inflow"),
}


def plan_for(name: str) -> Experiment:
    try:
        return EXPERIMENTS[name]
    except KeyError:
        raise KeyError(f"no experiment named {name!r}; experiments: "
                       + ", ".join(EXPERIMENTS)) from None
