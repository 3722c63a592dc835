"""omega-rm: gantry (work in progress)."""
