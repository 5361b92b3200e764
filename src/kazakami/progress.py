"""Progress bars for long work: one tqdm setting for every command.

On a terminal a bar redraws in place. Anywhere else (a log file, CI, a pipe) redraws would be a
stream of carriage returns; there each redraw becomes one plain line, at most every
`LOG_INTERVAL` seconds, and the final state one line more.
"""

from __future__ import annotations

import sys

from tqdm import tqdm

LOG_INTERVAL = 30.0  # seconds between lines when not on a terminal


class _Lines:
    """A file for tqdm that writes each redraw of a bar as one line."""

    def __init__(self, stream):
        self.stream = stream

    def write(self, text: str) -> None:
        line = text.replace("\r", "").rstrip()
        if line:
            self.stream.write(line + "\n")

    def flush(self) -> None:
        self.stream.flush()


def progress_bar(iterable=None, **kwargs) -> tqdm:
    """A tqdm bar (same arguments) on stderr: in place on a terminal, a line now and then
    elsewhere."""
    stream = kwargs.pop("file", None) or sys.stderr
    if not getattr(stream, "isatty", lambda: False)():
        kwargs.update(file=_Lines(stream), ascii=True, dynamic_ncols=False,
                      mininterval=max(kwargs.get("mininterval", 0.1), LOG_INTERVAL),
                      maxinterval=max(kwargs.get("maxinterval", 10.0), LOG_INTERVAL))
    return tqdm(iterable, **kwargs)
