import os

from hypothesis import settings

# CI runs a fixed, derandomised set of examples so a run is reproducible.
settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True)
settings.register_profile("dev", deadline=None)
# `make mutation`: derandomised and, with tests/examples.py, 3/10 of the examples.
settings.register_profile("mutation", derandomize=True, deadline=None, max_examples=30)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "dev"))
