"""Run outputs: frames, the step log, checkpoints and the resolved scene (SPEC §7)."""
