"""scripts/mkdocs_hooks.py: the site's equations become MathML at build time."""

import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "scripts"))

import mkdocs_hooks  # noqa: E402


def test_inline_and_display_equations_become_mathml():
    page = ('<p>with <span class="arithmatex">\\(\\beta &lt; 1\\)</span> and</p>\n'
            '<div class="arithmatex">\\[W(x, u) \\leftarrow \\gamma\\]</div>')
    out = mkdocs_hooks.mathml(page)
    assert out.count("<math") == 2 and 'display="inline"' in out and 'display="block"' in out
    assert "<mi>&#x003B2;</mi>" in out and "<mo>&#x0003C;</mo>" in out and "arithmatex\">\\(" not in out


def test_text_without_equations_is_unchanged():
    page = "<p>$ python scripts/train_svic.py</p>"
    assert mkdocs_hooks.mathml(page) == page


def test_an_equation_that_cannot_be_read_names_itself():
    with pytest.raises(ValueError, match=r"cannot render the equation 'x\^'"):
        mkdocs_hooks.mathml('<span class="arithmatex">\\(x^\\)</span>')
