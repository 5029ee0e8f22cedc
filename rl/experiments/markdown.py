"""Markdown for the experiments' reports: a table from its header and its rows."""


def table(header, rows, align=None):
    """A markdown table, one line per row.

    Args:
      header: the column names.
      rows: sequences of cells (each shown with `str`), as long as `header`.
      align: None for plain `|---|` rules, or one letter per column, "l" (`---`) or
        "r" (`---:`), for spaced rules `| --- | ---: |`.
    """
    header = list(header)
    if align is None:
        rule = "|" + "---|" * len(header)
    elif len(align) != len(header) or set(align) - {"l", "r"}:
        raise ValueError(f"align must be one of l, r per column ({len(header)}), got {align!r}")
    else:
        rule = "| " + " | ".join("---:" if a == "r" else "---" for a in align) + " |"
    lines = [line(header), rule]
    for row in rows:
        row = list(row)
        if len(row) != len(header):
            raise ValueError(f"a row must have {len(header)} cells, got {len(row)}: {row!r}")
        lines.append(line(row))
    return "\n".join(lines)


def line(cells):
    """One table line: `| a | b |`."""
    return "| " + " | ".join(map(str, cells)) + " |"
