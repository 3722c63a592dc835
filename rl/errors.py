"""The RL layer's exception root: :class:`RLError`."""


class RLError(Exception):
    """An error of the RL layer (a diverged training, a damaged checkpoint)."""


class RunDamaged(RLError, ValueError):
    """A run folder's checkpoint, log or model cannot be read back as what training
    wrote; the message names the file."""
