"""The README is a front door: short, the two commands first, then how to train and watch a
controller, and a link to every guide. Its code blocks run with every page's
(tests/test_docs.py)."""

import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
FIRST_SCREEN = "\n".join(README.splitlines()[:60])


def test_the_readme_is_at_most_200_lines():
    assert len(README.splitlines()) <= 200


def test_the_two_commands_and_how_to_train_and_watch_come_first():
    assert "make test" in FIRST_SCREEN and "make reproduce" in FIRST_SCREEN
    assert "scripts/train_svic.py" in FIRST_SCREEN
    assert "scripts/render_rollout.py --controller" in FIRST_SCREEN


def test_every_guide_is_linked_and_every_link_is_there():
    guides = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "docs" / "guides").glob("*.md"))
    links = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", README)
    assert [guide for guide in guides if guide not in links] == []
    assert [link for link in links if not (ROOT / link).exists()] == []


def test_no_result_is_copied_in():
    """A measured result lives in its results page: no shares of seeds nor medians here."""
    assert re.findall(r"\d+(?:\.\d+)?% of|median \d", README) == []
