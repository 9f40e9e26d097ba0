"""Probe series: a column ``t`` then one column per recorded quantity (rank 0 writes)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np


class ProbeSeries:
    def __init__(self, columns: list[str]):
        self.columns = list(columns)
        self._rows: list[list[float]] = []

    def record(self, t: float, values) -> None:
        self._rows.append([t, *map(float, values)])

    @property
    def data(self) -> np.ndarray:
        return np.array(self._rows).reshape(-1, len(self.columns) + 1)

    def column(self, name: str) -> np.ndarray:
        return self.data[:, 1 + self.columns.index(name)]

    def write_csv(self, path: Path) -> None:
        with open(path, "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(["t", *self.columns])
            for row in self._rows:
                writer.writerow([repr(x) for x in row])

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
