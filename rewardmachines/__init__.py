"""omega-rm: rewardmachines (work in progress)."""
