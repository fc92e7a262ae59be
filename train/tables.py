"""Our Table II beside the paper's: episodes summarised into rows per shape (`summarise`),
the rows as a Markdown table with the paper's numbers in parentheses (`format_table`)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ebvs_gym.sim.shapes import PAPER_SHAPES, shape_names

if TYPE_CHECKING:
    from ebvs_gym.train.records import EpisodeResult

__all__ = [
    "PAPER_ENV_IDS",
    "PAPER_TABLE_II",
    "format_place_table",
    "format_table",
    "format_value",
    "places",
    "summarise",
    "time_column",
]

PAPER_COLUMNS = (
    "trials",
    "success_rate",
    "mean_grasp_error_mm",
    "max_grasp_error_mm",
    "max_n_switch",
)
# The paper's Table II (real UR10, 5 trials per shape): mean / max e_grasp (mm), max N_switch.
PAPER_TABLE_II = {
    shape: dict(zip(PAPER_COLUMNS, row, strict=True))
    for shape, row in {
        "triangle": (5, 1.0, 10.2, 16.0, 1),
        "rectangle": (5, 1.0, 14.0, 19.0, 1),
        "pentagon": (5, 1.0, 24.2, 45.5, 4),
        "all": (15, 1.0, 16.1, 45.5, 4),
    }.items()
}


# The tasks of the paper's Table II (v1 is v0 made learnable: the same task and metrics).
PAPER_ENV_IDS = ("ebvs_gym/EBVSPick-v0", "ebvs_gym/EBVSPick-v1")


def places(results: list[EpisodeResult]) -> bool:
    """Whether the episodes are pick and place's (their records have a place error)."""
    return any(r.place_error_mm is not None for r in results)


def summarise(results: list[EpisodeResult]) -> dict[str, dict[str, float]]:
    """Table II rows per shape and over all shapes."""
    rows: dict[str, dict[str, float]] = {}
    names = dict.fromkeys([*shape_names(), *(r.shape for r in results)])  # the registry's order
    groups = {s: [r for r in results if r.shape == s] for s in names}
    groups["all"] = results
    for name, group in groups.items():
        if not group:
            continue
        errors = np.array(
            [r.grasp_error_mm for r in group if r.success and np.isfinite(r.grasp_error_mm)]
        )
        times = [r.time_s for r in group if r.success]
        rows[name] = {
            "trials": len(group),
            "success_rate": float(np.mean([r.success for r in group])),
            "mean_grasp_error_mm": float(errors.mean()) if errors.size else float("nan"),
            "max_grasp_error_mm": float(errors.max()) if errors.size else float("nan"),
            "max_n_switch": int(max(r.n_switch for r in group)),
            "mean_n_switch": float(np.mean([r.n_switch for r in group])),
            "mean_time_to_grasp_s": float(np.mean(times)) if times else float("nan"),
            "mean_wall_s": float(np.mean([r.wall_s for r in group])),
        }
        if places(group):
            placed = np.array([r.place_error_mm for r in group], dtype=float)
            placed = placed[np.isfinite(placed)]
            del rows[name]["mean_time_to_grasp_s"]  # the episode ends at the place
            rows[name] |= {
                "placed": int(placed.size),
                "mean_place_error_mm": float(placed.mean()) if placed.size else float("nan"),
                "max_place_error_mm": float(placed.max()) if placed.size else float("nan"),
                "mean_time_to_place_s": float(np.mean(times)) if times else float("nan"),
            }
    return rows


def format_value(value: float, fmt: str) -> str:
    """``format(value, fmt)``, or '-' for NaN: a mean or max over no episodes (nothing grasped,
    or nothing succeeded)."""
    return "-" if isinstance(value, float) and math.isnan(value) else format(value, fmt)


def time_column(env_id: str) -> str:
    """The heading of the table's time column: the time to grasp on Pick, to success (held
    at the grasp pose) on Reach."""
    return "mean time to success (s)" if "Reach" in env_id else "mean time to grasp (s)"


def format_place_table(rows: dict[str, dict[str, float]]) -> str:
    """A Markdown table of pick and place (`summarise`'s rows with the place keys): success,
    e_grasp over the successes (as Table II), e_place over every episode whose object came
    to rest after a release (a placement off the target included), N_switch and the time to
    place. The paper publishes no place figures: nothing stands beside them."""
    lines = [
        "| shape | trials | success | mean e_grasp (mm) | max e_grasp (mm) | mean e_place (mm) "
        "| max e_place (mm) | max N_switch | mean time to place (s) |",
        "|" + "---|" * 9,
    ]
    for name, r in rows.items():
        lines.append(
            f"| {name} | {r['trials']} | {format_value(r['success_rate'], '.0%')} "
            f"| {format_value(r['mean_grasp_error_mm'], '.1f')} "
            f"| {format_value(r['max_grasp_error_mm'], '.1f')} "
            f"| {format_value(r['mean_place_error_mm'], '.1f')} "
            f"| {format_value(r['max_place_error_mm'], '.1f')} "
            f"| {format_value(r['max_n_switch'], 'd')} "
            f"| {format_value(r['mean_time_to_place_s'], '.1f')} |"
        )
    return "\n".join(lines)


def format_table(
    rows: dict[str, dict[str, float]],
    with_paper: bool = True,
    time_heading: str = "mean time to grasp (s)",
) -> str:
    """A Markdown table of our Table II with the paper's numbers beside (``with_paper``),
    like with like: a shape's row beside the paper's row of that shape, the "all" row beside
    the paper's (its 15 trials over its three shapes) only where ours is over those three.
    ``time_heading`` heads the last column (`time_column`)."""
    head = (
        "| shape | trials | success | mean e_grasp (mm) | max e_grasp (mm) | max N_switch "
        f"| {time_heading} |"
    )
    lines = [head, "|" + "---|" * 7]
    paper_rows = dict(PAPER_TABLE_II)
    if set(rows) - {"all"} != set(PAPER_SHAPES):
        del paper_rows["all"]
    shown = False
    for name, r in rows.items():
        paper = paper_rows.get(name) if with_paper else None
        shown = shown or paper is not None

        def both(key: str, fmt: str, r: dict = r, paper: dict | None = paper) -> str:
            ours = format_value(r[key], fmt)
            return f"{ours} ({format_value(paper[key], fmt)})" if paper else ours

        lines.append(
            f"| {name} | {r['trials']} ({paper['trials'] if paper else '-'}) "
            f"| {both('success_rate', '.0%')} | {both('mean_grasp_error_mm', '.1f')} "
            f"| {both('max_grasp_error_mm', '.1f')} | {both('max_n_switch', 'd')} "
            f"| {format_value(r['mean_time_to_grasp_s'], '.1f')} |"
        )
    if shown:
        lines.append("")
        lines.append("Paper's values (real UR10, 5 trials per shape) in parentheses.")
    return "\n".join(lines)
