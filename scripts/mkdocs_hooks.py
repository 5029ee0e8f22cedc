"""MkDocs hooks of the documentation site (mkdocs.yml's `hooks:`): equations as MathML.

pymdownx.arithmatex (generic mode) marks each `$...$` as `<span class="arithmatex">\\(…\\)</span>`
and each `$$...$$` block as `<div class="arithmatex">\\[…\\]</div>`; `on_page_content` turns
them into MathML with latex2mathml, which browsers draw natively, so the site shows its
equations from disk with no script and no network.
"""

import html
import re

from latex2mathml.converter import convert

# arithmatex's generic output: the TeX, HTML-escaped, between \( \) or \[ \].
MATH = re.compile(r'<(span|div) class="arithmatex">\\[(\[](.*?)\\[)\]]</\1>', re.S)


def mathml(page_html):
    """`page_html` with every arithmatex equation replaced by its MathML (display for the
    `$$` blocks, inline for `$`). A TeX latex2mathml cannot read raises ValueError naming it."""

    def replace(match):
        tag, tex = match[1], html.unescape(match[2]).strip()
        try:
            math = convert(tex, display="block" if tag == "div" else "inline")
        except Exception as error:  # latex2mathml raises its own types for bad TeX
            raise ValueError(f"cannot render the equation {tex!r} as MathML: {error}") from error
        return f'<div class="arithmatex">{math}</div>' if tag == "div" else math

    return MATH.sub(replace, page_html)


def on_page_content(html_text, page, **_):
    try:
        return mathml(html_text)
    except ValueError as error:
        raise ValueError(f"{page.file.src_path}: {error}") from None
