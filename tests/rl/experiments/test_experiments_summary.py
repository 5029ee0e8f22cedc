"""The claims table's rows (`rl.experiments.summary`): checked on the way in and out."""

import json

import pytest

from rl.experiments import summary

ROW = ("balances after 38 failures", "38 (the chapter's run)", "12",
       "quartiles 8–20; 94% balanced", 32, 300, "holds")


def test_rows_round_trip_through_summary_json_in_field_order(tmp_path):
    rows = [summary.row(*ROW), summary.row("exact", "γ = 0.9", "γ = 0.9", "exact", 0, None,
                                           "holds")]
    path = summary.write(rows, tmp_path)
    assert path == tmp_path / "summary.json"
    data = json.loads(path.read_text())
    assert list(data) == ["rows"] and list(data["rows"][0]) == list(summary.FIELDS)
    assert summary.read(tmp_path) == rows and rows[1]["trials"] is None
    summary.write([], tmp_path)
    assert summary.read(tmp_path) == []


@pytest.mark.parametrize("index, value, field", [
    (0, "", "claim"), (2, 12, "ours"), (4, -1, "seeds"), (4, True, "seeds"),
    (5, 0, "trials"), (5, 2.5, "trials"), (6, " ", "verdict")])
def test_a_bad_field_is_named(index, value, field):
    values = list(ROW)
    values[index] = value
    with pytest.raises(ValueError, match=f"summary row {field}"):
        summary.row(*values)


def test_a_file_that_is_not_rows_is_refused(tmp_path):
    (tmp_path / "summary.json").write_text('{"rows": [{"claim": "x"}]}')
    with pytest.raises(ValueError, match="fields"):
        summary.read(tmp_path)
    (tmp_path / "summary.json").write_text("[1]")
    with pytest.raises(ValueError, match="rows"):
        summary.read(tmp_path)
    with pytest.raises(ValueError, match="fields"):
        summary.write([{**summary.row(*ROW), "extra": 1}], tmp_path)


def test_quartiles_read_beyond_the_budget_as_a_dash():
    assert summary.quartiles(8.0, 20.0, 0.94) == "quartiles 8–20; 94% balanced"
    assert summary.quartiles(8.0, float("inf")) == "quartiles 8–— (— beyond the budget)"
    assert summary.quartiles(float("inf"), float("inf"), 0.0) == (
        "quartiles beyond the budget; 0% balanced")
    assert summary.quartiles(1.5, 2.25, unit=" s") == "quartiles 1.5 s–2.25 s"


def test_the_claims_table_escapes_cells_and_dashes_what_does_not_apply():
    rows = [{**summary.row("a | b", "ref", "1", "exact", 0, None, "holds"), "section": "s"}]
    lines = summary.table(rows).splitlines()
    assert lines[0].startswith("| section | claim |") and len(lines) == 3
    assert lines[2] == "| s | a \\| b | ref | 1 | exact | — | — | **holds** |"
