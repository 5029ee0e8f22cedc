"""The learning montage: a seed's real SVIC learning trials, in order, with their cards."""

import imageio_ffmpeg
import numpy as np
import pytest
from PIL import Image

from rl.experiments import montage
from rl.svic import SVIC
from tasks import rendering

CONFIG = montage.MontageConfig(seed=0, time_limit=1.0, width=96, height=64, card_seconds=0.1,
                               head_seconds=0.2, tail_seconds=0.2, gif_seconds=0.2)


@pytest.fixture(scope="module")
def results():
    return montage.run(CONFIG)


def test_the_recorded_trials_are_the_learners(results):
    # the same seed on the batched simulator, as Figure 1-4 runs it
    reference = SVIC(CONFIG.svic_config(), [0])
    reference_records = []
    for record in reference.train():
        reference_records.append(record)
        if record.balanced or record.greedy_balanced:
            break
    assert results["records"] == reference_records
    records = results["records"]
    assert [r.trial for r in records] == list(range(1, len(records) + 1))
    assert records[-1].balanced or records[-1].greedy_balanced
    for record, states in zip(records, results["learning"]):
        assert len(states) == record.steps + 1
        assert [s.trial for s in states] == [record.trial] * len(states)
        assert states[0].time == 0.0 and states[0].reward is None
        if record.failed:       # the recorded trial ends where the learner's failed
            assert abs(np.degrees(states[-1].qpos[1])) >= 12 and states[-1].reward == -1


def test_cards_come_before_their_trials_in_order(results):
    segments = montage.segments(results)
    titles = [lines[0] for lines, _ in segments]
    records = results["records"]
    expected = [f"Trial {r.trial}" for r in records]
    if not records[-1].balanced:
        expected.append(f"After trial {records[-1].trial}: a greedy trial")
    assert titles == expected
    assert segments[0][0][1].startswith("failed after ")
    assert segments[0][0][2] == "0 failures before it, seed 0"
    assert "balanced: lasted the 1 s limit" in segments[-1][0]


def test_the_montage_video_has_every_frame_and_its_cards(results, tmp_path):
    out = montage.write(results, tmp_path)
    frames = imageio_ffmpeg.read_frames(str(out / CONFIG.video))
    meta = next(frames)
    frames = [np.frombuffer(f, np.uint8).reshape(64, 96, 3) for f in frames]
    assert meta["fps"] == 50
    items = montage.items(results)
    assert len(frames) == rendering.frame_count(items) == montage.frame_count(results) - 5
    background = np.array([24, 28, 36])
    is_card = [np.mean(np.abs(f.astype(int) - background).sum(axis=2) < 20) > 0.6
               for f in frames]
    expected = []
    for item in items:       # a card for its seconds, a State for one frame
        card = isinstance(item, rendering.Card)
        expected += [True] * round(item.seconds * 50) if card else [False]
    assert is_card == expected
    with Image.open(out / montage.BALANCING_GIF) as gif:
        assert gif.n_frames == 5 and gif.info["duration"] == 40
    report = (out / "report.md").read_text()
    assert "[montage.mp4](montage.mp4)" in report and "](balancing.gif)" in report
