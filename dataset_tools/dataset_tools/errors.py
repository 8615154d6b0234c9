"""The dataset tools' error types: bad input or output named in the message, raised by the
library and turned into one line and exit code 2 by ``rus_dataset`` (``cli.py``).

:class:`dataset_tools.corpus.CorpusError` and :class:`dataset_tools.episode.EpisodeError` are
:class:`DatasetError` too; a bag that is not a bag raises :class:`rus_bag.BagError`.
"""

from __future__ import annotations


class DatasetError(ValueError):
    """Input, output or a parameter the dataset tools cannot use; the message names it."""


class OutputError(DatasetError):
    """An output or work path cannot be written as asked (a file where a directory is needed,
    a directory where a file is, a missing work directory). Raised before any work, so nothing
    is written and nothing that exists is touched."""


class TableError(DatasetError):
    """A CSV table (``chunks.csv``) is missing, unreadable or malformed; the message names the
    path and, for a bad cell, its row (1 = the first after the header) and column."""


class ParameterError(DatasetError):
    """An analysis parameter is out of range; the message names the parameter."""
