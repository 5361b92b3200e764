"""The explosion model of Takeshita et al. (§3): pair terms, per-particle terms, the pair pass."""
