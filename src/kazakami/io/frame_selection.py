"""Parsing ``--frames`` specifications.

A specification is a comma-separated list of items, each either a frame
number ``N`` or a range ``A:B`` / ``A:B:S`` with Python slice meaning
(B excluded, either end may be left out: ``10:``, ``:50``, ``::5``).
Numbers are frame numbers (the NNNNNN of ``frame_NNNNNN.npz``), not
positions in the list of files.
"""

from __future__ import annotations

from .errors import RunFolderError

Item = int | tuple[int | None, int | None, int]


def parse_frames(spec: str) -> list[Item]:
    """``"0:10,15,20:40:5"`` -> ``[(0, 10, 1), 15, (20, 40, 5)]``.

    Raises :class:`RunFolderError` naming the offending item.
    """
    if spec is None or not str(spec).strip():
        raise RunFolderError("empty --frames specification")
    items: list[Item] = []
    for raw in str(spec).split(","):
        part = raw.strip()
        if not part:
            raise RunFolderError(f"bad --frames {spec!r}: empty item")
        try:
            if ":" in part:
                bits = part.split(":")
                if len(bits) > 3:
                    raise ValueError
                vals = [int(b) if b.strip() else None for b in bits]
                start, stop = vals[0], vals[1]
                step = vals[2] if len(vals) == 3 and vals[2] is not None else 1
                if step <= 0 or any(v is not None and v < 0 for v in (start, stop)):
                    raise ValueError
                items.append((start, stop, step))
            else:
                n = int(part)
                if n < 0:
                    raise ValueError
                items.append(n)
        except ValueError:
            raise RunFolderError(
                f"bad --frames {spec!r}: {part!r} is not a frame number N or a range A:B[:S] "
                "(non-negative integers, B excluded)"
            ) from None
    return items


def select_frames(items: list[Item], available, require_listed: bool = True) -> list[int]:
    """Frame numbers picked by ``items`` among ``available`` (sorted, unique).

    Ranges pick only existing frames.  A single number that does not exist
    raises :class:`RunFolderError` when ``require_listed``, else it is kept.
    """
    avail = sorted({int(a) for a in available})
    have = set(avail)
    chosen: set[int] = set()
    for it in items:
        if isinstance(it, tuple):
            start, stop, step = it
            lo = 0 if start is None else start
            for a in avail:
                if a >= lo and (stop is None or a < stop) and (a - lo) % step == 0:
                    chosen.add(a)
        else:
            if it not in have and require_listed:
                span = f"{avail[0]}..{avail[-1]}" if avail else "none"
                raise RunFolderError(f"frame {it} not found (frames present: {span})")
            chosen.add(it)
    return sorted(chosen)
