"""CSV tables read cell by cell, with errors that name the path, the row and the column (the
per-frame features CSV of ``episode.py``, ``chunks.csv`` for the statistics)."""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Iterator, Sequence
from decimal import ROUND_HALF_EVEN, Decimal, InvalidOperation
from pathlib import Path

from dataset_tools.errors import DatasetError

_TRUE = {'1', 'true', 'yes'}
_FALSE = {'0', 'false', 'no'}


class Row:
    """One CSV row's cells by column name; a bad cell raises ``error`` naming its column and
    row (1 = the first row after the header)."""

    def __init__(self, path: Path, row_no: int, cells: list[str], col: dict[str, int],
                 error: type[DatasetError]) -> None:
        self.path, self.row_no, self.cells, self.col = path, row_no, cells, col
        self._error = error

    def error(self, name: str, why: str) -> DatasetError:
        return self._error(f'{self.path}: row {self.row_no}, column {name!r}: {why}')

    def text(self, name: str) -> str:
        i = self.col[name]
        if i >= len(self.cells):
            raise self.error(name, 'no cell (the row is short)')
        return self.cells[i].strip()

    def number(self, name: str, allow_empty: bool = False, finite: bool = False) -> float:
        text = self.text(name)
        if not text and allow_empty:
            return math.nan
        try:
            v = float(text)
        except ValueError:
            raise self.error(name, f'{text!r} is not a number') from None
        if finite and not math.isfinite(v):
            raise self.error(name, f'{text!r} is not a finite number')
        return v

    def time_ns(self, name: str) -> int:
        """Seconds to int ns exactly (a float would lose nanoseconds of epoch times)."""
        text = self.text(name)
        try:
            d = Decimal(text)
        except InvalidOperation:
            raise self.error(name, f'{text!r} is not a number') from None
        if not d.is_finite():
            raise self.error(name, f'{text!r} is not a finite time')
        return int((d * 1_000_000_000).to_integral_value(ROUND_HALF_EVEN))

    def flag(self, name: str) -> bool:
        text = self.text(name).lower()
        if text not in _TRUE | _FALSE:
            raise self.error(name, f'{text!r} is not 1/0 or true/false')
        return text in _TRUE


def read_rows(path: str | os.PathLike, columns: Sequence[str],
              error: type[DatasetError]) -> Iterator[Row]:
    """The non-blank rows of a CSV file whose header has ``columns`` (in any order, among
    others; names stripped of spaces, a UTF-8 BOM allowed). ``error`` for a file that cannot be
    read, is not text CSV or lacks a column."""
    path = Path(path)
    try:
        f = open(path, newline='', encoding='utf-8-sig')
    except OSError as exc:
        raise error(f'{path}: cannot read: {exc.strerror or exc}') from None
    with f:
        try:
            reader = csv.reader(f)
            header = [h.strip() for h in next(reader, [])]
            missing = [c for c in columns if c not in header]
            if missing:
                raise error(f'{path}: missing column {missing[0]!r} (the header has {header}; '
                            f'needs {list(columns)})')
            col = {c: header.index(c) for c in columns}
            for row_no, cells in enumerate(reader, start=1):
                if any(c.strip() for c in cells):
                    yield Row(path, row_no, cells, col, error)
        except (csv.Error, UnicodeDecodeError) as exc:
            raise error(f'{path}: not a readable CSV: {exc}') from None
