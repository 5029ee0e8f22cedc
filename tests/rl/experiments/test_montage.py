"""The learning montage: a seed's real SVIC learning trials, in order, with their cards."""

import dataclasses

import imageio_ffmpeg
import numpy as np
import pytest
from PIL import Image

from rl.experiments import montage, summary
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
    assert summary.read(out) == []          # a video of one seed checks no claim
    frames = imageio_ffmpeg.read_frames(str(out / CONFIG.video))
    meta = next(frames)
    frames = [np.frombuffer(f, np.uint8).reshape(64, 96, 3) for f in frames]
    assert meta["fps"] == 50
    items = montage.items(results)
    gif_frames = round(CONFIG.gif_seconds * 50)
    assert len(frames) == rendering.frame_count(items) == montage.frame_count(results) - gif_frames
    background = np.array([24, 28, 36])
    is_card = [np.mean(np.abs(f.astype(int) - background).sum(axis=2) < 20) > 0.6
               for f in frames]
    expected = []
    for item in items:       # a card for its seconds, a State for one frame
        card = isinstance(item, rendering.Card)
        expected += [True] * round(item.seconds * 50) if card else [False]
    assert is_card == expected
    with Image.open(out / montage.BALANCING_GIF) as gif:       # 50 fps: 2 hundredths a frame
        assert gif.n_frames == gif_frames
        for index in range(gif.n_frames):
            gif.seek(index)
            assert gif.info["duration"] == 20
    raw = (out / montage.BALANCING_GIF).read_bytes()           # the delays as written
    delays = [int.from_bytes(raw[i + 4:i + 6], "little") for i in range(len(raw) - 6)
              if raw[i:i + 3] == b"\x21\xf9\x04"]
    assert delays == [2] * gif_frames
    report = (out / "report.md").read_text()
    assert "[montage.mp4](montage.mp4)" in report and "](balancing.gif)" in report


@pytest.mark.parametrize("time_limit, balanced_by", [(1.0, "learning"), (1.5, "greedy")])
def test_records_of_a_batch_that_trained_the_seed_give_the_same_montage(time_limit, balanced_by):
    # Figure 1-4's way: the seed among others in one batch, on the batched simulator,
    # with a larger budget; the montage then runs the last greedy trial itself
    config = dataclasses.replace(CONFIG, time_limit=time_limit)
    results = montage.run(config)
    last = results["records"][-1]
    assert (last.balanced, last.greedy_balanced) == (balanced_by == "learning",
                                                     balanced_by == "greedy")
    svic = dataclasses.replace(config.svic_config(), max_trials=40)
    batch = SVIC(svic, [3, 0, 5])
    batch.run()
    replayed = montage.run(config, trained=(svic, batch.records))
    assert [r.as_dict() for r in replayed["records"]] == [r.as_dict() for r in results["records"]]
    for role in ("learning", "greedy"):
        assert len(replayed[role]) == len(results[role])
        for ours, theirs in zip(replayed[role], results[role]):
            assert len(ours) == len(theirs)
            for a, b in zip(ours, theirs):
                assert (a.trial, a.time, a.action, a.reward) == (b.trial, b.time, b.action, b.reward)
                assert a.qpos.tobytes() == b.qpos.tobytes() and a.qvel.tobytes() == b.qvel.tobytes()


def test_records_that_do_not_reach_balance_are_not_used(results):
    svic = CONFIG.svic_config()
    batch = SVIC(dataclasses.replace(svic, max_trials=1), [0])
    batch.run()
    assert not batch.records[0].balanced and not batch.records[0].greedy_balanced
    again = montage.run(CONFIG, trained=(svic, batch.records))
    assert [r.as_dict() for r in again["records"]] == [r.as_dict() for r in results["records"]]


def test_records_of_another_learner_are_refused():
    other = dataclasses.replace(CONFIG.svic_config(), learning_rate=0.2)
    with pytest.raises(ValueError, match="differs from the montage's learner"):
        montage.run(CONFIG, trained=(other, []))
    with pytest.raises(TypeError, match="trained"):
        montage.run(CONFIG, trained=({}, []))
    with pytest.raises(ValueError, match="greedy_starts must be 1"):
        dataclasses.replace(CONFIG, learner='{"greedy_starts": 3}')
