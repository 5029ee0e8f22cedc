"""Markdown tables for the experiments' reports (`rl.experiments.markdown`)."""

import pytest

from rl.experiments import markdown


def test_markdown_table():
    assert markdown.table(["a", "b"], [[1, "x"]]) == "| a | b |\n|---|---|\n| 1 | x |"
    assert markdown.table(["a", "b"], [], align="lr") == "| a | b |\n| --- | ---: |"
    with pytest.raises(ValueError, match="align"):
        markdown.table(["a"], [], align="c")
    with pytest.raises(ValueError, match="cells"):
        markdown.table(["a", "b"], [[1]])
