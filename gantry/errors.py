"""The gantry package's exception root: every error it raises about a cell, a bound, a
sweep or a run folder is a :class:`GantryError` (and a ``ValueError``, as before)."""


class GantryError(ValueError):
    """A cell, bound, sweep or run that cannot be used; the message says where and why."""


#: The exit status of a command stopped by Ctrl-C or SIGTERM before its work was done.
INTERRUPTED = 130
