"""The errors ``rus2`` reports: a message on stderr and a non-zero exit, never a traceback."""

from __future__ import annotations

EXIT_FAILURE = 1   # the graph said no: unknown name, refused value, no answer in time
EXIT_USAGE = 2     # the command line itself is wrong (argparse's code too)


class CliError(Exception):
    """A failure ``rus2`` reports as ``rus2: <message>`` and exits with ``code``."""

    def __init__(self, message: str, code: int = EXIT_FAILURE) -> None:
        super().__init__(message)
        self.code = code


class BadValue(CliError):
    """A value given on the command line (a parameter value, a request's YAML) is unusable."""

    def __init__(self, message: str) -> None:
        super().__init__(message, EXIT_USAGE)
