"""Rendered frames per second at 320×240 on this machine's GL (software EGL, Mesa's
llvmpipe, where there is no GPU): our cart-pole against dm_control's own.

(a) peer: `dm_control.suite.load("cartpole", "balance").physics.render(240, 320,
    camera_id=0)`, its default camera and its shadows.
(b) ours, rendered the same way: `tasks.load("cartpole", "balance").physics.render(
    240, 320, camera_id="tracking")`, shadows as `tasks.cartpole.Physics.render`
    decides (none on a software rasteriser).
(c) ours as a video frame: `tasks.rendering.Renderer(320, 240).frame(state)`, (b) with
    the action's arrow in the scene and the text overlay.
(d) (b) with its spot light's shadow forced on (`render_flag_overrides={"shadow":
    True}`), against which (b) shows what drawing the shadow only on a GPU saves.

Each renders the states of a random rollout in turn, once per round, three rounds
interleaved, and keeps its best.
"""

import itertools

import numpy as np
from dm_control import suite

import tasks
from benchmarks.common import Comparison, interleaved_rates
from tasks import rendering
from tasks.controllers import RandomActions

WIDTH, HEIGHT = 320, 240


def _states(env, steps=200):
    return list(rendering.rollout(env, RandomActions(0), steps))


def _cycling(physics, states, draw):
    cycle = itertools.cycle(states)

    def call():
        state = next(cycle)
        physics.data.qpos[:], physics.data.qvel[:] = state.qpos, state.qvel
        physics.forward()
        draw()
    return call


def compare(quick):
    peer_env = suite.load("cartpole", "balance", task_kwargs={"random": 0})
    ours_env = tasks.load("cartpole", "balance", task_kwargs={"random": 0})
    states = _states(ours_env)
    peer, ours = peer_env.physics, ours_env.physics
    renderer = rendering.Renderer(WIDTH, HEIGHT)
    frames = itertools.cycle(states)
    candidates = {
        "peer": _cycling(peer, [s._replace(qpos=np.asarray(s.qpos)) for s in states],
                         lambda: peer.render(HEIGHT, WIDTH, camera_id=0)),
        "ours": _cycling(ours, states,
                         lambda: ours.render(HEIGHT, WIDTH, camera_id="tracking")),
        "frame": lambda: renderer.frame(next(frames)),
        "shadow": _cycling(ours, states, lambda: ours.render(
            HEIGHT, WIDTH, camera_id="tracking", render_flag_overrides={"shadow": True})),
    }
    for call in candidates.values():       # GL contexts and shaders before timing
        call()
    rates = interleaved_rates({name: (1, call) for name, call in candidates.items()},
                              min_seconds=0.3 if quick else 1.0)
    renderer.close()
    return [Comparison(f"cartpole render {WIDTH}x{HEIGHT} vs dm_control suite cartpole",
                       rates["ours"], rates["peer"], "frames/s", 1.0),
            Comparison(f"rendering.Renderer frame {WIDTH}x{HEIGHT} (arrow, text) vs suite",
                       rates["frame"], rates["peer"], "frames/s", 1.0),
            Comparison(f"cartpole render {WIDTH}x{HEIGHT} as drawn vs its shadow forced on",
                       rates["ours"], rates["shadow"], "frames/s", 1.0)]
