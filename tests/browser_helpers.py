"""Debian's headless Chromium driven by Selenium through the system's chromedriver
(nothing is downloaded), for the tests that look at a page in a real browser."""

import os
import time

import pytest

CHROMIUM, CHROMEDRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"
INSTALL = ("needs Debian's chromium and chromium-driver: run `apt-get install -y chromium "
           "chromium-driver` as root (.ci/run does it when it can)")
needs_chromium = pytest.mark.skipif(
    not (os.access(CHROMIUM, os.X_OK) and os.access(CHROMEDRIVER, os.X_OK)), reason=INSTALL)
WIDTH, HEIGHT = 640, 480
# Without the background-networking flags, Chromium keeps trying hosts a closed network
# refuses; --allow-file-access-from-files lets a page read its site's files from disk.
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         f"--window-size={WIDTH},{HEIGHT}")


def chromium(profile, *flags):
    """A Selenium driver of Chromium with its own profile folder `profile`, keeping the
    pages' console messages (`driver.get_log("browser")`)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in (*FLAGS, *flags, f"--user-data-dir={profile}"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(executable_path=CHROMEDRIVER), options=options)


def wait_for(condition, timeout, what):
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            pytest.fail(f"no {what} within {timeout} s")
        time.sleep(0.5)
