"""The scene subsystem's exception: a scene that cannot be used, one message per problem (raised
by the loader, the resolution scaling and the paper's rules; the CLI prints one line each)."""

from __future__ import annotations

from collections.abc import Iterable


class SceneError(ValueError):
    """A scene that cannot be used; `problems` holds one message per problem."""

    def __init__(self, problems: Iterable[str], source: str = "scene"):
        self.problems = list(problems)
        self.source = source
        super().__init__(f"{source}: " + "; ".join(self.problems))

    def __str__(self) -> str:
        lines = [f"{self.source}: {len(self.problems)} problem(s):"]
        lines += [f"  {p}" for p in self.problems]
        return "\n".join(lines)
