"""An evaluation's records: each episode's outcome in the paper's terms (`EpisodeResult`),
written as episodes.json, episodes.csv and summary.json (`write_results`)."""

from __future__ import annotations

import csv
import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

from ebvs_gym.train.tables import summarise

__all__ = ["EVALUATION_MARKER", "EpisodeResult", "write_results"]

EVALUATION_MARKER = "episodes.json"  # every evaluation folder holds it (from the first episode)
OPTIONAL = ("place_error_mm",)  # fields written only where the task has them


@dataclass
class EpisodeResult:
    """One episode's outcome, in the paper's terms."""

    shape: str
    seed: int
    success: bool
    grasp_error_mm: float
    n_switch: int  # tracking losses while servoing at the working height (the paper's N_switch)
    n_switch_total: int  # including those of the descent, where corners leave the view
    steps: int
    time_s: float
    wall_s: float
    failure: str
    frames_rendered: int
    path: list[tuple[float, float, int]] = field(default_factory=list, repr=False)
    # Pick and place only (None elsewhere, and then not written: the records of the other
    # tasks stay as they were): the top-face centre to the target when the object came to
    # rest after its last release (mm; NaN: never released).
    place_error_mm: float | None = None


def write_results(results: list[EpisodeResult], out_dir: Path) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    records = [
        {k: v for k, v in asdict(r).items() if k != "path" and not (k in OPTIONAL and v is None)}
        for r in results
    ]
    (out_dir / "episodes.json").write_text(json.dumps(records, indent=2))
    with open(out_dir / "episodes.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(records[0]))
        writer.writeheader()
        writer.writerows(records)
    (out_dir / "summary.json").write_text(json.dumps(summarise(results), indent=2))
