"""The documentation site builds strict (a broken link, a missing page or an unresolved API
reference fails) and reads in a real browser from disk: its headings, no console error,
equations as MathML, and search with no network."""

import ast
import os
import pathlib
import re
import subprocess
import sys

import pytest

from browser_helpers import chromium, needs_chromium, wait_for

ROOT = pathlib.Path(__file__).resolve().parents[1]
MKDOCS = pathlib.Path(sys.executable).with_name("mkdocs")


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The site, built once with `make docs`'s command into a temporary folder."""
    out = tmp_path_factory.mktemp("site")
    done = subprocess.run([str(MKDOCS), "build", "--strict", "--site-dir", str(out)], cwd=ROOT,
                          capture_output=True, text=True, timeout=600,
                          env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert done.returncode == 0, f"mkdocs build --strict failed:\n{done.stderr[-6000:]}"
    return out


def test_the_site_builds_strict_with_every_page(site):
    nav = re.findall(r"^\s+- (?:[\w ]+: )?([\w/.-]+\.md)$", (ROOT / "mkdocs.yml").read_text(),
                     re.M)
    assert nav and [page for page in nav if not (site / page).with_suffix(".html").exists()] == []


def test_every_module_is_in_the_api_reference():
    """A new module of `rl` or `tasks` shows in the reference only once a page names it."""
    named = set(re.findall(r"^::: ([\w.]+)", "\n".join(
        page.read_text() for page in (ROOT / "docs" / "api").glob("*.md")), re.M))
    modules = set()
    for top in ("rl", "tasks"):
        for path in (ROOT / top).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            if path.name == "__init__.py":   # a package counts where it defines code
                parts = parts[:-1]
                if not any(isinstance(node, (ast.FunctionDef, ast.ClassDef))
                           for node in ast.parse(path.read_text()).body):
                    continue
            modules.add(".".join(parts))
    assert sorted(modules - named) == []


def test_equations_are_mathml(site):
    page = (site / "guides" / "svic.html").read_text()
    assert "<math" in page and 'class="arithmatex">\\(' not in page


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    driver = chromium(tmp_path_factory.mktemp("chromium"), "--allow-file-access-from-files")
    yield driver
    driver.quit()


def console_errors(driver):
    return [entry["message"] for entry in driver.get_log("browser") if entry["level"] == "SEVERE"]


@needs_chromium
@pytest.mark.parametrize("page, heading", [("index.html", "RL Control Lab"),
                                           ("guides/cmac.html", "CMAC"),
                                           ("api/svic.html", "rl.svic")])
def test_a_page_opens_from_disk_with_its_heading_and_no_console_error(site, browser, page,
                                                                      heading):
    from selenium.webdriver.common.by import By

    browser.get((site / page).as_uri())
    wait_for(lambda: browser.find_elements(By.CSS_SELECTOR, "article h1"), 30, "heading")
    assert heading in browser.find_element(By.CSS_SELECTOR, "article h1").text
    assert console_errors(browser) == []


@needs_chromium
def test_search_finds_the_cmac_guide_offline(site, browser):
    from selenium.webdriver.common.by import By

    browser.get((site / "index.html").as_uri())
    wait_for(lambda: browser.find_elements(By.CSS_SELECTOR, "input[data-md-component=search-query]"),
             30, "search box")
    browser.execute_script("document.querySelector('label[for=__search]').click()")
    box = browser.find_element(By.CSS_SELECTOR, "input[data-md-component=search-query]")
    box.send_keys("CMAC")

    def results():
        return [link.get_attribute("href") for link in
                browser.find_elements(By.CSS_SELECTOR, ".md-search-result__link")]

    wait_for(lambda: any("guides/cmac.html" in href for href in results()), 60,
             "the CMAC guide among the search results")
    assert console_errors(browser) == []
