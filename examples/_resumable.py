"""The resumable table the study scripts of examples/ share: one CSV row per finished
run, appended and flushed as runs finish in a process pool, so that a killed study
resumes where it stopped.  (Grids of plain runs are better run as sweeps:
``vertexflow sweep``, docs/sweeps.md; these studies measure what a sweep does not.)"""

from __future__ import annotations

import csv
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Callable


def load_rows(path: Path, text_columns=()) -> list[dict]:
    """The rows of the table ``path`` (none if it does not exist yet), every value a
    float but those of ``text_columns``."""
    if not path.exists():
        return []
    with path.open() as f:
        return [{k: v if k in text_columns else float(v) for k, v in row.items()}
                for row in csv.DictReader(f)]


def run_and_append(path: Path, columns, rows: list, jobs: int, run: Callable, todo,
                   describe: Callable) -> None:
    """``run(*job)`` for every job of ``todo`` on ``jobs`` processes; each row it returns
    is appended to the table ``path`` (header ``columns``) and flushed at once, added to
    ``rows`` and printed as ``[k/n] describe(row)``."""
    todo = list(todo)
    new_file = not path.exists() or path.stat().st_size == 0
    with path.open("a", newline="") as f, ProcessPoolExecutor(max_workers=jobs) as pool:
        writer = csv.DictWriter(f, fieldnames=columns)
        if new_file:
            writer.writeheader()
            f.flush()
        futures = [pool.submit(run, *job) for job in todo]
        for k, future in enumerate(as_completed(futures), 1):
            row = future.result()
            writer.writerow(row)
            f.flush()
            rows.append(row)
            print(f"[{k}/{len(todo)}] {describe(row)}", flush=True)
