"""The claims table: each experiment's headline numbers as rows of `summary.json`.

Every experiment's `write` puts `summary.json` = {"rows": [row, ...]} in its run
directory, a row being {"claim", "reference", "ours", "spread", "seeds", "trials",
"verdict"}: the chapter's claim or the lab's headline, the number it is set against
(the chapter's, or an anchor such as pole.c's run), ours with its spread over seeds,
how many seeds and trials per seed (None where trials do not apply) and the verdict.
`scripts/reproduce.py` joins them into REPORT.md's first table.

    rows = [summary.row("balances after 38 failures", "38 (the chapter's run)", "12",
                        "quartiles 8–20; 94% balanced", 32, 300, "holds")]
    summary.write(rows, "out/figure_1_4")     # out/figure_1_4/summary.json
"""

import json
import math
import pathlib

from rl.common import io

FIELDS = ("claim", "reference", "ours", "spread", "seeds", "trials", "verdict")
FILE = "summary.json"
TEXT_FIELDS = ("claim", "reference", "ours", "spread", "verdict")


def row(claim, reference, ours, spread, seeds, trials, verdict):
    """One row, checked: the text fields non-empty strings, `seeds` an int >= 0 (0 for
    an exact result), `trials` an int >= 1 or None."""
    out = dict(zip(FIELDS, (claim, reference, ours, spread, seeds, trials, verdict)))
    check_row(out)
    return out


def check_row(entry):
    """Raises ValueError naming the field unless `entry` is a row of `FIELDS`."""
    if not isinstance(entry, dict) or tuple(entry) != FIELDS:
        keys = list(entry) if isinstance(entry, dict) else entry
        raise ValueError(f"a summary row must have the fields {list(FIELDS)} in order, "
                         f"got {keys!r}")
    for name in TEXT_FIELDS:
        if not isinstance(entry[name], str) or not entry[name].strip():
            raise ValueError(f"summary row {name} must be a non-empty string, "
                             f"got {entry[name]!r}")
    seeds, trials = entry["seeds"], entry["trials"]
    if not isinstance(seeds, int) or isinstance(seeds, bool) or seeds < 0:
        raise ValueError(f"summary row seeds must be an int >= 0, got {seeds!r}")
    if trials is not None and (not isinstance(trials, int) or isinstance(trials, bool)
                               or trials < 1):
        raise ValueError(f"summary row trials must be an int >= 1 or None, got {trials!r}")


def write(rows, out):
    """Writes {"rows": rows} to `out`/summary.json atomically; returns its path."""
    rows = list(rows)
    for entry in rows:
        check_row(entry)
    return io.write_json_atomic(pathlib.Path(out) / FILE, {"rows": rows})


def read(run_dir):
    """The rows of `run_dir`/summary.json, each checked."""
    path = pathlib.Path(run_dir) / FILE
    data = json.loads(path.read_text())
    rows = data.get("rows") if isinstance(data, dict) else None
    if not isinstance(rows, list):
        raise ValueError(f"{path}: expected an object with a list \"rows\", got {data!r}")
    for entry in rows:
        check_row(entry)
    return rows


def _cell(text):
    return str(text).replace("|", "\\|").replace("\n", " ")


def table(rows):
    """The claims table of `rows`, each with its "section" (REPORT.md's first table and the
    results page's): the reference, ours, its spread over seeds and the verdict; "—" for
    the seeds of an exact result and the trials where none apply."""
    lines = [f"| {row['section']} | {_cell(row['claim'])} | {_cell(row['reference'])} "
             f"| {_cell(row['ours'])} | {_cell(row['spread'])} | {row['seeds'] or '—'} "
             f"| {'—' if row['trials'] is None else row['trials']} | **{_cell(row['verdict'])}** |"
             for row in rows]
    return "\n".join(["| section | claim | reference | ours | spread over seeds | seeds "
                      "| trials | verdict |", "|---|---|---|---|---|---|---|---|", *lines])


def quartiles(q1, q3, share=None, fmt=None, unit=""):
    """The spread of a median: "quartiles a–b" (a quartile beyond the budget, inf, as
    "—", said once), and the share balanced where given."""
    text = fmt or _number
    ends = [("—" if math.isinf(q) else f"{text(q)}{unit}") for q in (q1, q3)]
    spread = (f"quartiles {ends[0]}–{ends[1]}" if "—" not in ends else
              f"quartiles {ends[0]}–{ends[1]} (— beyond the budget)" if ends[0] != "—" else
              "quartiles beyond the budget")
    return spread if share is None else f"{spread}; {share:.0%} balanced"


def _number(value):
    if value is None or (isinstance(value, float) and (math.isnan(value) or math.isinf(value))):
        return "—"
    return str(int(value)) if float(value).is_integer() else f"{value:.3g}"
