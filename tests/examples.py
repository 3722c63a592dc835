"""How many examples a property test runs: its own number, or fewer under `make mutation`."""

import os

MUTATION = os.environ.get("HYPOTHESIS_PROFILE") == "mutation"


def examples(n: int) -> int:
    """`n`; under the `mutation` profile 3/10 of it, at least 10, so that a whole mutation
    run fits a session (every surviving mutant runs every property test that reaches it)."""
    return max(10, n * 3 // 10) if MUTATION else n
