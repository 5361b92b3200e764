"""The exception of reading a run folder back (`io.run_reader`, `io.frame_selection`)."""


class RunFolderError(Exception):
    """A run folder that cannot be read (missing folder, no frames, a bad frame file, a bad
    `--frames` specification or bad settings): the renderer's bad input
    (`kazakami.render.RenderError` is this class) and the exporters'.

    The CLI prints the message and exits with status 2.
    """
