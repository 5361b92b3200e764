"""Contact sheet: one row per run, one column per frame, with labels.

Like a paper figure comparing, say, boundary settings at a glance.  Tiles
come from ``OUT/render/frame_NNNNNN.png`` when present (scaled to the tile
size) or are rendered on the fly at the tile size.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from ..io.frame_selection import parse_frames, select_frames
from ..io.run_reader import list_frames, load_frame, read_run
from ..progress import progress_bar
from ..scene.render_settings import RenderSettings
from ..size_guard import check_image, check_memory
from .errors import RenderError
from .frame import render_frame
from .run import override

_PAPER = (255, 255, 255)
_INK = (20, 20, 20)
_MISSING = (200, 200, 200)


def _font(size: int):
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1 has only the fixed bitmap font
        return ImageFont.load_default()


def _wrap(draw: ImageDraw.ImageDraw, text: str, font, width: int) -> list[str]:
    """Greedy word wrap of ``text`` to ``width`` pixels (long words are cut)."""
    lines: list[str] = []
    for word in text.replace("_", "_\u200b").split():
        word = word.replace("\u200b", "")
        if lines and draw.textlength(lines[-1] + " " + word, font=font) <= width:
            lines[-1] += " " + word
            continue
        while draw.textlength(word, font=font) > width and len(word) > 1:
            cut = len(word)
            while cut > 1 and draw.textlength(word[:cut], font=font) > width:
                cut -= 1
            lines.append(word[:cut])
            word = word[cut:]
        lines.append(word)
    return lines


def _frame_time(path: Path) -> float | None:
    try:
        with np.load(path, allow_pickle=False) as z:
            return float(z["time"]) if "time" in z.files else None
    except Exception:
        return None


def contact_sheet(
    run_dirs,
    frames,
    output="sheet.png",
    settings: RenderSettings | None = None,
    width: int | None = None,
    height: int | None = None,
    labels=None,
    rerender: bool = False,
    progress: bool = True,
) -> Path:
    """Write a contact sheet PNG and return its path.

    ``run_dirs``: run folders (rows).  ``frames``: frame numbers (columns),
    or a spec string such as ``"50,100,150"`` or ``"0:300:50"``.  Tiles are
    ``width`` x ``height`` (default 320 x 180, keeping the runs' aspect).
    ``settings`` replace each run's own ``[render]`` settings when given
    (then every tile is rendered, since existing PNGs may have another look).
    ``labels`` replace the row labels (default: ``[scene] name`` or the
    folder name).  ``rerender`` ignores existing ``OUT/render`` PNGs.
    A frame a run lacks gets a grey "missing" tile.
    """
    runs = [Path(r) for r in run_dirs]
    if not runs:
        raise RenderError("no run folders given")
    output = Path(output)
    if not output.parent.is_dir():
        raise RenderError(f"output folder does not exist: {output.parent}")
    if output.suffix.lower() not in (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".webp", ".bmp"):
        raise RenderError(f"output {output} should end in .png (or another image suffix)")
    infos = [read_run(r) for r in runs]
    available = [list_frames(r) for r in runs]
    if labels is not None and len(labels) != len(runs):
        raise RenderError(f"{len(labels)} labels for {len(runs)} runs")

    if isinstance(frames, str):
        items = parse_frames(frames)
        union = sorted(set().union(*[set(a) for a in available]))
        numbers = select_frames(items, union, require_listed=False)
    else:
        numbers = sorted({int(f) for f in frames})
    if not numbers:
        raise RenderError(f"--frames {frames!r} selects no frames")
    if len(numbers) * len(runs) > 400:
        raise RenderError(
            f"{len(runs)} runs x {len(numbers)} frames is too big for one sheet (max 400 tiles)"
        )
    if all(not (set(numbers) & set(a)) for a in available):
        raise RenderError(f"none of the frames {numbers} exist in any of the runs")

    base = settings or infos[0].settings
    tw = width or 320
    th = height or max(8, round(tw * base.height / base.width))

    pad = 6
    title = _font(max(11, th // 11))
    small = _font(max(10, th // 13))
    probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    label_w = max(110, min(220, tw // 2))
    head_h = int(2.6 * title.size) if hasattr(title, "size") else 34

    W = label_w + len(numbers) * (tw + pad) + pad
    H = head_h + len(runs) * (th + pad) + pad
    check_image(tw, th, "--tile-width/--tile-height: one tile")
    check_memory(3.0 * W * H, f"the sheet ({W} x {H} pixels, RGB)", override=None)
    sheet = Image.new("RGB", (W, H), _PAPER)
    draw = ImageDraw.Draw(sheet)

    # Column headers: frame number and, where the frame file says, its time.
    for c, n in enumerate(numbers):
        x = label_w + c * (tw + pad) + tw // 2
        src = next((a[n] for a in available if n in a), None)
        t = _frame_time(src) if src is not None else None
        draw.text((x, pad), f"frame {n}", fill=_INK, font=title, anchor="ma")
        if t is not None:
            draw.text((x, pad + int(1.25 * getattr(title, "size", 12))), f"t = {t:.2f} s",
                      fill=_INK, font=small, anchor="ma")

    jobs = [(r, c) for r in range(len(runs)) for c in range(len(numbers))]
    for r, c in progress_bar(jobs, desc="sheet", unit="tile", disable=not progress):
        info, avail, n = infos[r], available[r], numbers[c]
        x0 = label_w + c * (tw + pad)
        y0 = head_h + r * (th + pad)
        if n not in avail:
            draw.rectangle([x0, y0, x0 + tw - 1, y0 + th - 1], fill=_MISSING)
            draw.text((x0 + tw // 2, y0 + th // 2), f"no frame {n}",
                      fill=_INK, font=small, anchor="mm")
            continue
        png = info.path / "render" / f"frame_{n:06d}.png"
        reuse = not rerender and settings is None
        if reuse and png.is_file() and png.stat().st_mtime >= avail[n].stat().st_mtime:
            tile = Image.open(png).convert("RGB")
            if tile.size != (tw, th):
                tile = tile.resize((tw, th), Image.Resampling.LANCZOS)
        else:
            st = override(settings or info.settings, width=tw, height=th)
            frame = load_frame(avail[n])
            tile = Image.fromarray(render_frame(frame, st, frame["domain_size"]))
        sheet.paste(tile, (x0, y0))

    # Row labels, wrapped into the left column and centred on the row.
    for r, info in enumerate(infos):
        text = labels[r] if labels is not None else info.name
        lines = _wrap(probe, str(text), title, label_w - 2 * pad)[:6]
        lh = int(1.2 * getattr(title, "size", 12))
        y = head_h + r * (th + pad) + th // 2 - lh * len(lines) // 2
        for i, line in enumerate(lines):
            draw.text((label_w - pad, y + i * lh), line, fill=_INK, font=title, anchor="ra")

    sheet.save(output)
    return output
