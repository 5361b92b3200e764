"""The paper's runs: Table 1 as built-in scene names, and the paper's rules taken literally.

A built-in name with a setting suffix, `NAME-inflow`, `NAME-periodic` or `NAME-upwind`, is the
paper's run of that domain (§6.2): the boundary setting of §5, the lattice as placed
(`air.settle = "none"`) and, for upwind inflow, the paper's own variant of the rule
(`boundary.upwind.variant = "paper"`). The bare `NAME` is the same domain with kazakami's
defaults (a settled atmosphere, the `farfield` upwind variant).
"""

from __future__ import annotations

import json
from importlib import resources

SETTING_NAMES = ("inflow", "periodic", "upwind")

#: Table 1's rows in its order: (figure label as in the table, built-in scene name).
TABLE1_RUNS: tuple[tuple[str, str], ...] = (
    *((f"8-{i + 1}", f"fig8-{s}") for i, s in enumerate(SETTING_NAMES)),
    *((f"9-{i + 1}{size}", f"fig9{size}-{s}") for i, s in enumerate(SETTING_NAMES)
      for size in "abcd"),
    ("10", "fig10-upwind"),
    ("11", "fig11-upwind"),
)


def apply_paper_rules(raw: dict, setting: str) -> dict:
    """Turn a raw built-in scene into the paper's run under `setting` (in place)."""
    raw.setdefault("boundary", {})["setting"] = setting
    raw["boundary"].setdefault("upwind", {})["variant"] = "paper"
    raw.setdefault("air", {})["settle"] = "none"
    return raw


def table1() -> list[dict]:
    """The rows of the paper's Table 1 (`table1.json`: counts, steps, seconds, sizes), each with
    its built-in scene name under `"scene"`."""
    rows = json.loads((resources.files(__package__) / "table1.json").read_text())["rows"]
    names = dict(TABLE1_RUNS)
    return [{**row, "scene": names[row["figure"]]} for row in rows]
