"""scripts/render_rollout.py and scripts/learning_montage.py: their outputs and their errors."""

import pathlib
import subprocess
import sys

import pytest
from PIL import Image

import tasks
from rl.experiments import training
from rl.svic import SVICConfig, controllers
from tasks import rendering

SCRIPTS = pathlib.Path(__file__).resolve().parents[2] / "scripts"
sys.path.insert(0, str(SCRIPTS))

import learning_montage  # noqa: E402
import render_rollout  # noqa: E402
from script_helpers import run_main  # noqa: E402


@pytest.mark.parametrize("main", [render_rollout.main, learning_montage.main])
def test_help(main):
    result = run_main(main, ["--help"])
    assert result.returncode == 0 and "usage" in result.stdout


def test_render_rollout_writes_the_video(tmp_path, capsys):
    out = tmp_path / "clip.gif"
    path = render_rollout.main(["--controller", "random", "--seed", "3", "--seconds", "0.2",
                                "--width", "64", "--height", "48", "--camera", "fixed",
                                "--task", "goal", "--out", str(out)])
    assert path == out and f"wrote {out}" in capsys.readouterr().out
    with Image.open(out) as gif:
        assert gif.n_frames == 10 and gif.size == (64, 48)


@pytest.mark.parametrize("argv, message", [
    (["--width", "65"], "needs an even width and height, got 65x48"),
    (["--width", "4000"], "width must be an integer <= 1920"),
    (["--camera", "side"], "camera must be one of ['fixed', 'tracking']"),
    (["--camera", "7"], "camera must be an integer <= 1"),
    (["--seconds", "0"], "argument --seconds: must be positive"),
    (["--controller", "no/such/run"], "controller 'no/such/run' is neither one of"),
    (["--seed", "-1"], "seed must be a seed in >= 0"),
    (["--task", "swing"], "argument --task: invalid choice: 'swing'"),
    (["--out", "{tmp}/clip.avi"], "video path must end in one of ('.mp4', '.gif')"),
    (["--out", "{tmp}/file/clip.mp4"], "is not a directory, so"),
])
def test_render_rollout_errors_are_one_line(tmp_path, capsys, argv, message):
    (tmp_path / "file").write_text("")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    if "--out" not in argv:
        argv += ["--out", str(tmp_path / "clip.mp4")]
    with pytest.raises(SystemExit) as exit_:
        render_rollout.main(["--height", "48", *(["--width", "64"] if "--width" not in argv
                                                  else []), *argv])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and len(err.splitlines()) == 1 and message in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_render_rollout_error_from_the_shell_is_one_line(tmp_path):
    result = subprocess.run([sys.executable, str(SCRIPTS / "render_rollout.py"),
                             "--controller", str(tmp_path), "--out", str(tmp_path / "v.mp4")],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and len(result.stderr.splitlines()) == 1, result.stderr
    assert "holds none of kept.json, policies.json and checkpoint.json" in result.stderr


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A real run on a ±2.4 m track whose trials last 0.1 s: a video of 0.3 s shows three."""
    run_dir = tmp_path_factory.mktemp("run")
    config = SVICConfig(max_trials=2, time_limit=0.1, track_limit=2.4)
    learner, log = training.start(run_dir, config, [0, 1])
    training.train(run_dir, learner, log)
    return run_dir


TINY = ["--seconds", "0.3", "--width", "32", "--height", "24", "--camera", "fixed"]


def frames(path):
    with Image.open(path) as gif:
        out = []
        for index in range(gif.n_frames):
            gif.seek(index)
            out.append(gif.convert("RGB").tobytes())
        return out


def test_a_run_renders_its_kept_b_policy_on_its_own_task(run_dir, tmp_path, capsys):
    out = tmp_path / "run.gif"
    assert render_rollout.main(["--controller", str(run_dir), *TINY, "--out", str(out)]) == out
    controller = controllers.load(run_dir)
    assert controller.taken.startswith("seed 0's kept (b) policy from ")
    assert capsys.readouterr().out.splitlines()[0] == f"controller: {controller.taken}"
    task, task_kwargs = controller.task()
    assert task_kwargs["track_limit"] == 2.4 and task_kwargs["time_limit"] == 0.1
    for kwargs, equal in ((task_kwargs, True), ({}, False)):
        env = tasks.load("cartpole", task, {**kwargs, "random": 0})
        expected = rendering.render(tmp_path / "expected.gif",
                                    rendering.rollout(env, controller.policy, 15), 32, 24,
                                    "fixed")
        assert (frames(out) == frames(expected)) is equal


def test_a_kept_json_with_kept_a_is_rendered(run_dir, tmp_path, capsys):
    out = tmp_path / "a.gif"
    render_rollout.main(["--controller", str(run_dir / "kept.json"), "--kept", "a",
                         "--seed", "1", "--task", "balance", "--track-limit", "2.4", *TINY,
                         "--out", str(out)])
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith(f"controller: seed 1's kept (a) policy from "
                               f"{run_dir / 'kept.json'} (kept at trial ")
    assert lines[-1] == f"wrote {out}" and len(frames(out)) == 15


@pytest.mark.parametrize("argv, words", [
    (["--task", "balance"], ["trained on balance with track_limit 2.4",
                             "asked for is balance with an unbounded track", "omit --task"]),
    (["--task", "barto"], ["asked for is barto: balance with track_limit 2.4, force 10"]),
    (["--num-actions", "2"], ["num_actions 2"]),
    (["--kept", "c"], ["--kept", "invalid choice"]),
])
def test_a_task_the_controller_was_not_trained_on_is_refused(run_dir, tmp_path, capsys, argv,
                                                             words):
    with pytest.raises(SystemExit) as exit_:
        render_rollout.main(["--controller", str(run_dir), *argv, *TINY, "--out",
                             str(tmp_path / "v.gif")])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and len(err.splitlines()) == 1, err
    assert all(word in err for word in words), err
    assert list(tmp_path.iterdir()) == []


def test_the_montage_bar_ends_at_the_first_balanced_trial():
    from rl.svic import SVIC

    records = []
    for record in SVIC(SVICConfig(max_trials=20, time_limit=0.5), [0]).train():
        records.append(record)
        if record.balanced or record.greedy_balanced:
            break
    with tqdm_quiet(total=20) as bar:
        for record in records:
            learning_montage.trial_done(bar, record)
        assert bar.n == bar.total == len(records) < 20


def tqdm_quiet(total):
    import io

    from tqdm import tqdm

    return tqdm(total=total, file=io.StringIO())


@pytest.mark.parametrize("argv, flag", [(["--width", "4000"], "--width"),
                                        (["--video", "m.avi"], "--video"),
                                        (["--fps", "30"], "--fps"),
                                        (["--seed", "-2"], "--seed")])
def test_learning_montage_errors_name_the_flag(tmp_path, capsys, argv, flag):
    with pytest.raises(SystemExit) as exit_:
        learning_montage.main(["--out", str(tmp_path / "m"), *argv])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and len(err.splitlines()) == 1 and flag in err, err
    assert not (tmp_path / "m").exists()


def test_the_benchmark_times_rendering_against_dm_control(tmp_path):
    import json

    import benchmark

    benchmark.main(["--quick", "--only", "rendering", "--out", str(tmp_path)])
    rows = json.loads((tmp_path / "benchmark.json").read_text())["rows"]
    assert [row["name"].split(" vs ")[1] for row in rows] == [
        "dm_control suite cartpole", "suite", "its shadow forced on"]
    assert all(row["ours"] > 0 and row["peer"] > 0 and row["unit"] == "frames/s"
               for row in rows)
