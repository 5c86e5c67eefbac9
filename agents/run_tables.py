"""The per-step CSV tables of a run folder (learning curve, nominal evaluations)."""

from __future__ import annotations

import csv
from pathlib import Path

Cell = float | bool


def read_rows(path: Path) -> list[dict[str, Cell]]:
    """The rows of a run's CSV table, numbers as floats and ``True``/``False`` as bools;
    empty when the file does not exist."""
    if not path.exists():
        return []
    with path.open(newline="") as handle:
        return [
            {k: v == "True" if v in ("True", "False") else float(v) for k, v in row.items()}
            for row in csv.DictReader(handle)
        ]


def truncate_rows(path: Path, timesteps: int) -> None:
    """Drop the rows written after ``timesteps`` (the checkpoint a run resumes from)."""
    if not path.exists():
        return
    with path.open(newline="") as handle:
        reader = csv.DictReader(handle)
        fields = reader.fieldnames or []
        rows = [row for row in reader if float(row["timesteps"]) <= timesteps]
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fields)
        writer.writeheader()
        writer.writerows(rows)
