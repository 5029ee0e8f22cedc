"""A CMAC fitting a fixed target from noisy samples (`rl.experiments.cmac_fit`): the sweep
job of the CMAC demonstrations' settings."""

import numpy as np
import pytest

from rl.experiments import cmac_fit


def test_a_seed_s_fit_does_not_depend_on_its_batch():
    config = cmac_fit.CMACFitConfig(samples=2000)
    batch = cmac_fit.run_seeds(config, [3, 5])
    assert [row["seed"] for row in batch] == [3, 5]
    assert cmac_fit.run_seeds(config, [5]) == batch[1:]
    assert all(0 < row["rmse"] < 1 and 0 <= row["colliding_fraction"] <= 1 for row in batch)


def test_more_samples_fit_the_target_better():
    few, many = (cmac_fit.run_seeds(cmac_fit.CMACFitConfig(samples=n, noise=0.0), [0])[0]
                 for n in (200, 5000))
    assert many["rmse"] < few["rmse"]


def test_the_targets_and_the_test_grid():
    x = np.array([[0.25], [0.5]])
    np.testing.assert_allclose(cmac_fit.target_1d(x), [1 - 0.5, 0], atol=1e-12)
    assert cmac_fit.grid(2, 3, points=4).shape == (3, 16, 2)


@pytest.mark.parametrize("field, value", [("dims", 3), ("samples", 0), ("learning_rate", 1.5),
                                          ("noise", -0.1)])
def test_a_bad_field_is_named(field, value):
    with pytest.raises(ValueError, match=field):
        cmac_fit.CMACFitConfig(**{field: value})
    with pytest.raises(TypeError, match="config must be a CMACFitConfig"):
        cmac_fit.run_seeds({}, [0])
