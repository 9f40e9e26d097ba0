"""Probe series: a column ``t`` then one column per recorded quantity (rank 0 writes)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from flexcreep.io import atomic


class ProbeSeries:
    def __init__(self, columns: list[str], on_record=None):
        """``on_record(series)``, if given, is called after every recorded row (the output
        folder flushes its series from there)."""
        self.columns = list(columns)
        self._rows: list[list[float]] = []
        self._lines = [",".join(["t", *self.columns]) + "\n"]  # the CSV, formatted once per row
        self._on_record = on_record

    def record(self, t: float, values) -> None:
        self._rows.append([float(t), *map(float, values)])  # floats: repr of a numpy 2 scalar is np.float64(…)
        if self._on_record is not None:
            self._on_record(self)

    @property
    def last_row(self) -> list[float]:
        """The last recorded row: t, then the values."""
        return self._rows[-1]

    def restore(self, rows: np.ndarray) -> None:
        """Hold ``rows`` (t and every column, as :attr:`data` gives them) and nothing else."""
        if rows.shape[1:] != (len(self.columns) + 1,):
            raise ValueError(f"rows of shape {rows.shape} for the {len(self.columns) + 1} columns {self.columns}")
        self._rows = [[float(x) for x in row] for row in rows]
        self._lines = self._lines[:1]

    def __len__(self) -> int:
        return len(self._rows)

    @property
    def data(self) -> np.ndarray:
        return np.array(self._rows).reshape(-1, len(self.columns) + 1)

    def column(self, name: str) -> np.ndarray:
        return self.data[:, 1 + self.columns.index(name)]

    def csv(self) -> str:
        """The series as CSV text (full precision: repr of every value)."""
        self._lines += [",".join(map(repr, row)) + "\n" for row in self._rows[len(self._lines) - 1 :]]
        return "".join(self._lines)

    def write_csv(self, path: Path) -> None:
        """Write (atomically: a kill never leaves half a file) the series as CSV."""
        atomic.write_text(path, self.csv())

    def extremes(self) -> dict:
        """Per column: max |value| and final value (the summary's probe block)."""
        data = self.data
        if data.shape[0] == 0:
            return {}
        return {
            name: {"max_abs": float(np.max(np.abs(data[:, i + 1]))), "final": float(data[-1, i + 1])}
            for i, name in enumerate(self.columns)
        }


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path) as f:
        header = f.readline().strip().split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
