"""The one exception type for bad user input.

Every loader (configs, trial specs, start states, data sets, checkpoints) raises
:class:`InputError` with the path of the offending field, so the CLI can print a
single line and exit with status 2 instead of a traceback.
"""

from __future__ import annotations


class InputError(ValueError):
    """Bad input from a user: names where (``field``) and what is wrong."""

    def __init__(self, field: str, problem: str):
        self.field = field
        self.problem = problem
        super().__init__(f"{field}: {problem}" if field else problem)

    def __reduce__(self):
        # Rebuilt from (field, problem), so the error survives pickling (e.g. from a Ray task).
        return (type(self), (self.field, self.problem))
