"""``python -m gantry.sim_entry``: the same as the ``gantry-sim`` command."""

from gantry.sim import cli

cli()
