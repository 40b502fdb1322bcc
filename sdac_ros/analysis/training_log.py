"""Reading the training logs of a run folder: progress.csv (one row per episode round or
update) and eval.csv (one row per evaluation), written by `sdac_ros.training.Trainer`."""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

__all__ = ['read_csv_columns', 'find_training_logs', 'cost_names_in']


def _number(text: str) -> float:
    text = text.strip()
    if text in ('', 'None', 'nan', 'NaN'):
        return math.nan
    if text in ('True', 'False'):
        return 1.0 if text == 'True' else 0.0
    try:
        return float(text)
    except ValueError:
        return math.nan


def read_csv_columns(path: str | Path) -> dict[str, np.ndarray]:
    """column → (rows,) float64 (non-numeric cells → nan; columns that are never numeric are
    dropped). FileNotFoundError / ValueError (no header) with the path."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f'training log {path} does not exist')
    with open(path, newline='') as f:
        reader = csv.DictReader(f)
        if not reader.fieldnames:
            raise ValueError(f'{path} has no CSV header')
        rows = list(reader)
    cols = {}
    for name in reader.fieldnames:
        values = np.array([_number(r.get(name) or '') for r in rows], dtype=np.float64)
        if len(values) == 0 or not np.all(np.isnan(values)):
            cols[name] = values
    return cols


def find_training_logs(path: str | Path) -> tuple[Path, Path | None]:
    """(progress.csv, eval.csv or None) from a CSV file or a run folder holding them."""
    path = Path(path)
    if path.is_dir():
        progress = path / 'progress.csv'
    else:
        progress = path
    if not progress.is_file():
        raise FileNotFoundError(f'no training log at {progress}')
    evals = progress.with_name('eval.csv')
    return progress, (evals if evals.is_file() and evals != progress else None)


def cost_names_in(columns: dict[str, np.ndarray]) -> list[str]:
    """Cost names from the 'cost_<name>' columns, in column order."""
    return [k[len('cost_'):] for k in columns if k.startswith('cost_')]
