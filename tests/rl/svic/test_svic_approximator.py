"""SVIC's CMACs and their inputs (`rl.svic.approximator`): the box, θ's regions between
given edges, initial weights and offsets."""

import dataclasses
import math

import numpy as np

from rl.ase_ace import observation_boxes
from svic_configs import POLE_C_BOXES
from rl.svic import SVIC, SVICConfig, cmac_inputs


# a layout under which greedy trials keep failing within the budget, so every trial has one
SMALL = SVICConfig(time_limit=2.0, max_trials=8, offsets="asymmetric")


def test_inputs_outside_the_box_clip_to_its_edge():
    learner = SVIC(SMALL, [4])
    learner.run()
    policy = learner.policy(0)
    upper = np.array(SMALL.upper)
    inside = {"state": upper, "cart_position": 0.0}
    outside = {"state": upper * np.array([1.0, 50.0, 3.0]), "cart_position": 0.0}
    np.testing.assert_array_equal(policy.action_values(inside), policy.action_values(outside))
    assert learner.clipped[0] > 0
    assert learner.clipped[0] == learner.records[-1].clipped




def test_angle_edges_give_the_tabular_cmac_pole_c_s_boxes():
    states = np.random.default_rng(0).uniform(-1, 1, (20_000, 4)) * [
        math.radians(12), math.radians(150), 1.5, 2.4]
    observation = {"state": states[:, :3], "cart_position": states[:, 3]}
    x, _ = cmac_inputs(POLE_C_BOXES, observation)
    boxes = observation_boxes(observation).tolist()

    def pairs(x):
        elements = POLE_C_BOXES.approximator(1).addresses(x[None])[0, :, 0, 0]   # action 0
        return set(zip(elements.tolist(), boxes))

    # one storage element per box and one box per element: the same partition of states
    assert len(pairs(x)) == len({e for e, _ in pairs(x)}) == len(set(boxes)) == 162
    even = cmac_inputs(dataclasses.replace(POLE_C_BOXES, angle_edges=()), observation)[0]
    assert len(pairs(even)) > 162                      # even regions are not pole.c's


def test_initial_weights_and_offsets_reach_the_cmacs():
    learner = SVIC(SVICConfig(initial_value=-0.5, offsets="asymmetric", time_limit=1.0), [3])
    np.testing.assert_allclose(learner.cmac.predict(np.zeros((1, 3))), -0.5)
    assert learner.cmac.config.offsets == "asymmetric"
    assert SVICConfig.from_dict(SVICConfig(initial_value=-1.0).to_dict()).initial_value == -1.0
