"""scripts/watch.py seen in a real browser: Debian's headless Chromium, driven by
Selenium through the system's chromedriver (nothing is downloaded)."""

import io
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import imageio.v3 as iio
import numpy as np

from browser_helpers import chromium, needs_chromium, wait_for
from live_helpers import free_port, is_free

pytestmark = needs_chromium

WATCH = pathlib.Path(__file__).resolve().parents[2] / "scripts" / "watch.py"


def screenshot(driver):
    return iio.imread(io.BytesIO(driver.get_screenshot_as_png()))[..., :3].astype(int)


def around_the_cart(image):
    """The middle of the picture, where the tracking camera keeps the cart and pole
    (clear of the text panel at the top left)."""
    height, width = image.shape[:2]
    return image[height // 4: height * 3 // 4, width * 2 // 5: width * 3 // 5]


def cart_coloured(region):
    """Pixels of the cart's and pole's orange: red well above blue."""
    red, green, blue = region[..., 0], region[..., 1], region[..., 2]
    return (red > blue + 60) & (red > green)


def cart_moved(first, second):
    """The fraction of the cart's region that changed between two pictures."""
    changed = np.abs(around_the_cart(first) - around_the_cart(second)).max(axis=-1) > 40
    return changed.mean()


def test_the_page_shows_the_cart_pole_moving(tmp_path):
    port = free_port()
    log = open(tmp_path / "watch.log", "w")
    watch = subprocess.Popen([sys.executable, str(WATCH), "--controller", "random",
                              "--port", str(port)], stdout=subprocess.PIPE, stderr=log,
                             text=True, env={**os.environ, "MUJOCO_GL": "egl"})
    profile = tempfile.mkdtemp(prefix="chromium-")
    driver = None
    pairs = []
    try:
        assert watch.stdout.readline().startswith("controller: ")   # which controller it took
        url = watch.stdout.readline().split()[2]
        assert url == f"http://127.0.0.1:{port}/"
        driver = chromium(profile)
        driver.get(url)
        wait_for(lambda: driver.execute_script(
            "return typeof currentModelCrc !== 'undefined' && currentModelCrc !== 0"),
            120, "model loaded in the page")
        wait_for(lambda: cart_coloured(around_the_cart(screenshot(driver))).sum() > 200,
                 120, "cart-pole on screen")
        # two screenshots a second apart; on a loaded machine the page may not have
        # drawn a new frame in between, so up to three such pairs
        while len(pairs) < 3 and not (pairs and cart_moved(*pairs[-1]) > 0.005):
            first = screenshot(driver)
            time.sleep(1.0)
            pairs.append((first, screenshot(driver)))
        assert watch.poll() is None, "watch.py stopped while being watched"
    finally:
        if driver is not None:
            driver.quit()
        watch.send_signal(signal.SIGINT)
        try:
            watch.wait(timeout=60)
        finally:
            if watch.poll() is None:        # never left behind, even when the test fails
                watch.kill()
                watch.wait()
            log.close()
        shutil.rmtree(profile, ignore_errors=True)
    for image in pairs[-1]:
        assert image.std() > 10                       # not blank
        region = around_the_cart(image)
        assert region.std() > 10 and cart_coloured(region).sum() > 200
    moved = [cart_moved(*pair) for pair in pairs]
    assert moved[-1] > 0.005, (f"the cart's region changed by only {moved} in "
                               f"{len(pairs)} pairs; watch.py said: "
                               f"{(tmp_path / 'watch.log').read_text()[-2000:]}")
    assert watch.returncode == 0 and is_free(port)
