"""The per-step log, `log.csv`: one row per step (SPEC §7)."""

from __future__ import annotations

import csv
from pathlib import Path

from ..faces import FACE_NAMES

COLUMNS = (
    ["step", "time", "dt", "dt_limit", "wall_time", "n_air", "n_flame", "n_wall", "n_pending"]
    + [f"outflow_{f}" for f in FACE_NAMES]
    + [f"inflow_{f}" for f in FACE_NAMES]
    + ["wall_corrections", "wall_impulse_x", "wall_impulse_y", "wall_impulse_z", "v_max",
       "kinetic_energy"]
)


class StepLog:
    """Appends rows to `log.csv`; on resume, rows after the checkpoint's step are dropped."""

    def __init__(self, path: Path, resume_after_step: int | None = None):
        self.path = Path(path)
        if resume_after_step is None or not self.path.exists():
            self._file = open(self.path, "w", newline="")  # noqa: SIM115 - kept open across calls
            self._writer = csv.writer(self._file)
            self._writer.writerow(COLUMNS)
        else:
            with open(self.path, newline="") as f:
                lines = f.read().splitlines(keepends=True)
            if lines and not lines[-1].endswith("\n"):
                lines.pop()  # a row cut short by a kill: "12" of "125,..." would read as step 12
            rows = list(csv.reader(lines))
            kept = [rows[0]] + [r for r in rows[1:] if r and int(r[0]) <= resume_after_step]
            self._file = open(self.path, "w", newline="")  # noqa: SIM115 - kept open across calls
            self._writer = csv.writer(self._file)
            self._writer.writerows(kept)
        self._file.flush()

    def write(self, row: dict) -> None:
        self._writer.writerow([_fmt(row[c]) for c in COLUMNS])

    def flush(self) -> None:
        self._file.flush()

    def close(self) -> None:
        self._file.close()


def _fmt(v):
    if isinstance(v, float):
        return repr(v)
    return v


def read_log(path: Path) -> dict[str, list]:
    """Columns of a `log.csv` as lists of numbers (strings where not numeric)."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    out: dict[str, list] = {c: [] for c in (rows[0].keys() if rows else COLUMNS)}
    for r in rows:
        for c, v in r.items():
            try:
                out[c].append(
                    float(v) if any(ch in v for ch in ".eE") or v in ("inf", "nan") else int(v)
                )
            except ValueError:
                out[c].append(v)
    return out
