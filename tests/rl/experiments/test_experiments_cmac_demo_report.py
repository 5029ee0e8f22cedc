"""The CMAC demonstrations' report (`rl.experiments.cmac_demo_report`): the sign test
and the offsets verdict it draws from the numbers."""

import numpy as np
import pytest

from rl.experiments import cmac_demo_report


def test_sign_test():
    assert cmac_demo_report.sign_test(0, 0) == 1.0
    assert cmac_demo_report.sign_test(5, 5) == 1.0
    assert cmac_demo_report.sign_test(5, 0) == cmac_demo_report.sign_test(0, 5) == 2 / 32
    assert cmac_demo_report.sign_test(8, 2) == pytest.approx(2 * (1 + 10 + 45) / 1024)
    assert cmac_demo_report.sign_test(55, 9) < 1e-8


def test_offsets_verdict_follows_the_numbers():
    rng = np.random.default_rng(0)
    uniform = 1 + rng.random((4, 8))  # 4 directions, 8 seeds
    curves = {}
    for j in range(4):
        curves[2, j, "uniform"] = {100: uniform[j], 1000: uniform[j]}
        # 100 samples: asymmetric lower in 28 of 32 pairs; 1000: in half of them.
        curves[2, j, "asymmetric"] = {100: uniform[j] * np.where(np.arange(8) < 7, 0.99, 1.01),
                                      1000: uniform[j] * np.where(np.arange(8) < 4, 0.99, 1.01)}
    cells = cmac_demo_report.offsets_cells(curves, [100, 1000], 4)
    assert [(c["wins"], c["losses"]) for c in cells] == [(28, 4), (16, 16)]
    verdict = cmac_demo_report.offsets_verdict(cells)
    assert "lower RMSE in 1 of 2 rows and uniform offsets in 0" in verdict
    assert "within noise (p ≥ 0.05) for 2-D at 1000 samples" in verdict
    assert "where it is within noise the choice rests on geometry" in verdict
    cells[0]["wins"], cells[0]["losses"] = 4, 28
    cells[0]["p"] = cmac_demo_report.sign_test(4, 28)
    assert "uniform offsets in 1 (2-D at 100 samples)" in cmac_demo_report.offsets_verdict(cells)
    assert "not on these numbers" in cmac_demo_report.offsets_verdict(cells)
