"""``python -m gantry.cli.sim_entry``: the same as the ``gantry-sim`` command."""

from gantry.cli import sim_cli

sim_cli()
