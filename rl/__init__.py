"""omega-rm: rl (work in progress)."""
