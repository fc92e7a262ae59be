"""The evaluation's summary (Table II's rows) and its Markdown tables, from hand-made episode
records: mixed outcomes whose failed episodes carry values that must not leak into the means
over successes, NaNs where nothing defines a value, every column at its place."""

import math
import warnings

import numpy as np
import pytest
from ebvs_gym.train.records import EpisodeResult
from ebvs_gym.train.tables import (
    format_place_table,
    format_table,
    format_value,
    places,
    summarise,
    time_column,
)


def result(shape, success, grasp_mm, *, n_switch=0, time_s=10.0, wall_s=1.0, place_mm=None):
    return EpisodeResult(
        shape, 0, success, grasp_mm, n_switch, n_switch + 1, 100, time_s, wall_s,
        "" if success else "timeout", 5, [], place_mm,
    )  # fmt: skip


def row_cells(table: str, name: str) -> list[str]:
    """The cells of the row named ``name`` (its first cell), stripped."""
    (line,) = [ln for ln in table.splitlines() if ln.startswith(f"| {name} |")]
    return [cell.strip() for cell in line.strip("|").split("|")]


# -- summarise ----------------------------------------------------------------------------
MIXED = [
    result("triangle", True, 4.0, n_switch=1, time_s=12.0, wall_s=2.0),
    result("triangle", False, 90.0, n_switch=5, time_s=40.0, wall_s=6.0),  # grasped off
    result("triangle", True, 10.0, n_switch=0, time_s=18.0, wall_s=4.0),
    result("triangle", True, np.nan, n_switch=2, time_s=30.0, wall_s=3.0),  # never grasped
    result("pentagon", False, 70.0, n_switch=3, time_s=50.0, wall_s=5.0),
]


def test_grasp_errors_and_times_are_over_the_successes_only():
    """The failed episodes' large grasp errors and long times would move every mean and
    max; a success without a finite grasp error counts for the rate, not the error."""
    rows = summarise(MIXED)
    triangle = rows["triangle"]
    assert triangle["trials"] == 4
    assert triangle["success_rate"] == 0.75
    assert triangle["mean_grasp_error_mm"] == 7.0  # (4 + 10) / 2, not the failure's 90
    assert triangle["max_grasp_error_mm"] == 10.0
    assert triangle["mean_time_to_grasp_s"] == 20.0  # (12 + 18 + 30) / 3
    assert triangle["max_n_switch"] == 5  # every episode's, the failure's included
    assert triangle["mean_n_switch"] == 2.0  # (1 + 5 + 0 + 2) / 4
    assert triangle["mean_wall_s"] == 3.75  # (2 + 6 + 4 + 3) / 4
    assert isinstance(triangle["max_n_switch"], int) and isinstance(triangle["trials"], int)


def test_a_shape_without_success_has_nan_means_and_the_all_row_pools_every_episode():
    rows = summarise(MIXED)
    pentagon = rows["pentagon"]
    assert pentagon["trials"] == 1 and pentagon["success_rate"] == 0.0
    assert math.isnan(pentagon["mean_grasp_error_mm"])
    assert math.isnan(pentagon["max_grasp_error_mm"])
    assert math.isnan(pentagon["mean_time_to_grasp_s"])
    assert pentagon["max_n_switch"] == 3 and pentagon["mean_wall_s"] == 5.0
    pooled = rows["all"]
    assert pooled["trials"] == 5 and pooled["success_rate"] == 0.6
    assert pooled["mean_grasp_error_mm"] == 7.0 and pooled["max_grasp_error_mm"] == 10.0
    assert pooled["mean_time_to_grasp_s"] == 20.0
    assert pooled["max_n_switch"] == 5 and pooled["mean_n_switch"] == 2.2
    assert pooled["mean_wall_s"] == 4.0
    assert set(pooled) == {
        "trials", "success_rate", "mean_grasp_error_mm", "max_grasp_error_mm", "max_n_switch",
        "mean_n_switch", "mean_time_to_grasp_s", "mean_wall_s",
    }  # fmt: skip


def test_rows_come_in_the_registrys_order_then_other_shapes_then_all():
    """Only shapes with episodes have a row; one the registry does not know follows its
    shapes, and "all" is last whatever the episodes' order."""
    episodes = [
        result("blob", True, 1.0),
        result("pentagon", True, 2.0),
        result("triangle", True, 3.0),
    ]
    rows = summarise(episodes)
    assert list(rows) == ["triangle", "pentagon", "blob", "all"]
    assert rows["blob"]["mean_grasp_error_mm"] == 1.0 and rows["blob"]["trials"] == 1
    assert summarise([]) == {}


def test_the_all_row_is_over_every_shape_not_the_last_one():
    rows = summarise([result("triangle", True, 2.0), result("rectangle", True, 8.0)])
    assert rows["triangle"]["mean_grasp_error_mm"] == 2.0
    assert rows["rectangle"]["mean_grasp_error_mm"] == 8.0
    assert rows["all"]["mean_grasp_error_mm"] == 5.0 and rows["all"]["trials"] == 2


# -- pick and place -----------------------------------------------------------------------
def test_place_errors_are_over_every_rest_after_a_release_and_times_over_successes():
    """e_place is taken wherever the object came to rest after a release (a placement off
    the target too), NaN (never released) left out; the time is to the place, successes
    only; the grasp errors stay over the successes."""
    episodes = [
        result("triangle", True, 2.0, time_s=20.0, place_mm=3.0),
        result("triangle", False, 40.0, time_s=60.0, place_mm=30.0),  # set down off the target
        result("triangle", False, 50.0, time_s=70.0, place_mm=np.nan),  # never released
        result("kite", True, 6.0, time_s=30.0, place_mm=9.0),
    ]
    assert places(episodes)
    rows = summarise(episodes)
    triangle = rows["triangle"]
    assert triangle["placed"] == 2
    assert triangle["mean_place_error_mm"] == 16.5 and triangle["max_place_error_mm"] == 30.0
    assert triangle["mean_time_to_place_s"] == 20.0
    assert triangle["mean_grasp_error_mm"] == 2.0 and triangle["max_grasp_error_mm"] == 2.0
    assert "mean_time_to_grasp_s" not in triangle  # the episode ends at the place
    pooled = rows["all"]
    assert pooled["placed"] == 3 and pooled["mean_place_error_mm"] == 14.0
    assert pooled["max_place_error_mm"] == 30.0 and pooled["mean_time_to_place_s"] == 25.0


def test_a_place_group_without_a_rest_or_a_success_has_nan_place_values():
    rows = summarise([result("triangle", False, np.nan, place_mm=np.nan)])
    row = rows["triangle"]
    assert row["placed"] == 0 and row["success_rate"] == 0.0
    for key in ("mean_place_error_mm", "max_place_error_mm", "mean_time_to_place_s"):
        assert math.isnan(row[key]), key


def test_places_is_whether_any_record_has_a_place_error():
    pick = [result("triangle", True, 1.0), result("triangle", False, 2.0)]
    assert not places(pick) and not places([])
    assert places([*pick, result("triangle", False, 2.0, place_mm=np.nan)])  # NaN: a place
    assert "placed" not in summarise(pick)["all"]


# -- formatting ---------------------------------------------------------------------------
def test_format_value_writes_a_dash_for_nan_only():
    assert format_value(float("nan"), ".1f") == "-"
    assert format_value(np.float64("nan"), ".1f") == "-"
    assert format_value(2.25, ".1f") == "2.2" and format_value(0.0, ".1f") == "0.0"
    assert format_value(3, "d") == "3" and format_value(0.75, ".0%") == "75%"


def test_time_column_names_success_on_reach_and_the_grasp_elsewhere():
    assert time_column("ebvs_gym/EBVSReach-v1") == "mean time to success (s)"
    assert time_column("ebvs_gym/EBVSPick-v1") == "mean time to grasp (s)"
    assert time_column("ebvs_gym/EBVSPickAndPlace-v1") == "mean time to grasp (s)"


def test_the_table_puts_each_value_in_its_column_beside_the_papers_shape():
    rows = summarise(MIXED)
    table = format_table(rows, time_heading="mean time to success (s)")
    lines = table.splitlines()
    assert lines[0] == (
        "| shape | trials | success | mean e_grasp (mm) | max e_grasp (mm) | max N_switch "
        "| mean time to success (s) |"
    )
    assert lines[1] == "|---|---|---|---|---|---|---|"
    assert row_cells(table, "triangle") == [
        "triangle", "4 (5)", "75% (100%)", "7.0 (10.2)", "10.0 (16.0)", "5 (1)", "20.0",
    ]  # fmt: skip
    assert row_cells(table, "pentagon") == [
        "pentagon", "1 (5)", "0% (100%)", "- (24.2)", "- (45.5)", "3 (4)", "-",
    ]  # fmt: skip
    # the "all" row is over triangle and pentagon, not the paper's three shapes: no paper
    assert row_cells(table, "all") == ["all", "5 (-)", "60%", "7.0", "10.0", "5", "20.0"]
    assert lines[-1] == "Paper's values (real UR10, 5 trials per shape) in parentheses."
    assert lines[-2] == ""


def test_the_all_row_stands_beside_the_papers_only_over_its_three_shapes():
    three = [result(s, True, 3.0) for s in ("triangle", "rectangle", "pentagon")]
    table = format_table(summarise(three))
    assert row_cells(table, "all")[:2] == ["all", "3 (15)"]
    assert row_cells(table, "all")[3] == "3.0 (16.1)"
    four = [*three, result("kite", True, 3.0)]
    table = format_table(summarise(four))
    assert row_cells(table, "all")[:3] == ["all", "4 (-)", "100%"]
    assert row_cells(table, "kite")[:2] == ["kite", "1 (-)"]
    assert row_cells(table, "triangle")[:2] == ["triangle", "1 (5)"]


def test_without_the_paper_or_its_shapes_no_parentheses_and_no_note():
    table = format_table(summarise(MIXED), with_paper=False)
    assert "Paper's values" not in table and not table.endswith("\n")
    assert row_cells(table, "triangle") == ["triangle", "4 (-)", "75%", "7.0", "10.0", "5", "20.0"]
    assert table.splitlines()[0].endswith("| mean time to grasp (s) |")  # the default heading
    kite_only = format_table(summarise([result("kite", True, 1.0)]))
    assert "Paper's values" not in kite_only and len(kite_only.splitlines()) == 4


def test_the_place_table_puts_each_value_in_its_column():
    episodes = [
        result("triangle", True, 2.0, n_switch=1, time_s=20.0, place_mm=3.0),
        result("triangle", False, 40.0, n_switch=4, time_s=60.0, place_mm=30.0),
    ]
    table = format_place_table(summarise(episodes))
    lines = table.splitlines()
    assert lines[0] == (
        "| shape | trials | success | mean e_grasp (mm) | max e_grasp (mm) | mean e_place (mm) "
        "| max e_place (mm) | max N_switch | mean time to place (s) |"
    )
    assert lines[1] == "|" + "---|" * 9 and len(lines) == 4
    assert row_cells(table, "triangle") == [
        "triangle", "2", "50%", "2.0", "2.0", "16.5", "30.0", "4", "20.0",
    ]  # fmt: skip
    none = format_place_table(summarise([result("pentagon", False, np.nan, place_mm=np.nan)]))
    assert row_cells(none, "pentagon") == ["pentagon", "1", "0%", "-", "-", "-", "-", "0", "-"]


@pytest.mark.parametrize("with_paper", [True, False])
def test_a_table_shows_no_nan(with_paper):
    rows = summarise([result("triangle", False, np.nan), result("blob", False, 5.0)])
    assert "nan" not in format_table(rows, with_paper=with_paper)


def test_an_evaluation_without_a_success_summarises_without_a_warning():
    """No mean over an empty list (numpy's "Mean of empty slice"): NaN written directly."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pick = summarise([result("triangle", False, 30.0)])
        place = summarise([result("triangle", False, 30.0, place_mm=np.nan)])
    assert math.isnan(pick["all"]["mean_time_to_grasp_s"])
    assert math.isnan(place["all"]["mean_time_to_place_s"])


def test_a_record_without_a_place_error_among_places_counts_as_not_placed():
    """Records of Pick (no place error) summarised with pick and place's: not placed."""
    episodes = [result("triangle", True, 2.0, place_mm=4.0), result("triangle", True, 3.0)]
    row = summarise(episodes)["triangle"]
    assert row["placed"] == 1 and row["mean_place_error_mm"] == 4.0
    assert row["max_place_error_mm"] == 4.0
