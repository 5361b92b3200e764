"""The renderer's bad input is a run folder, a frame selection or settings that cannot be read:
`RenderError` is `io.errors.RunFolderError` under the renderer's name."""

from ..io.errors import RunFolderError as RenderError

__all__ = ["RenderError"]
