"""Beyond-the-paper parts and the experiment machinery: assist overrides, the automatic
assist magnitude, the margin curriculum schedule, early stopping, studies, evaluation seeds."""

import json

import numpy as np
import pytest
import torch

from efgcl_train.assist import AssistPattern, apply_overrides
from efgcl_train.calibration import assist_alone, calibrate_scale, resolve_auto_magnitude
from efgcl_train.config import load_config, repo_root, set_override
from efgcl_train.curriculum import AdaptiveCurriculum
from efgcl_train.evaluate import load_teacher, run_episodes
from efgcl_train.factory import make_env, task_for
from efgcl_train.study import _rank, load_study, report, runs_of, train_command
from efgcl_train.train import early_stop_rule
from kleiyn_description import robot


# ------------------------------------------------------------ assist overrides
def test_assist_overrides_change_links_force_window_and_scale():
    cfg = load_config("backflip")
    assert task_for(cfg).assist == AssistPattern(links=("FL_scapula", "FR_scapula"), force=(0.0, 0.0, 175.0))
    cfg["assist"] = {"links": ["FL_thigh", "FR_thigh"], "force_z": 250, "window": [1.0, 1.05], "scale": 1.5}
    a = task_for(cfg).assist
    assert a.links == ("FL_thigh", "FR_thigh") and a.window == (1.0, 1.05)
    np.testing.assert_allclose(a.forces(np.zeros(2), robot.TOTAL_MASS), [[0, 0, 375.0]] * 2)
    env = make_env(dict(cfg, threads=1), num_envs=2)
    assert [env.model.body(int(b)).name for b in env.assist_bodies] == ["FL_thigh", "FR_thigh"]


@pytest.mark.parametrize(
    "bad, message",
    [
        ({"force": 3}, "unknown assist override"),
        ({"window": [1.1, 1.0]}, "must end after it starts"),
        ({"auto_magnitude": True}, "not resolved"),
    ],
)
def test_bad_assist_overrides_are_refused(bad, message):
    with pytest.raises(ValueError, match=message):
        apply_overrides(AssistPattern(links=("FL_scapula",)), bad)


def test_force_override_is_refused_for_the_jump_height_force():
    with pytest.raises(ValueError, match="f_jump"):
        task_for(dict(load_config("jump"), assist={"force_z": 100}))


# ------------------------------------------------------- automatic magnitude
def test_assist_alone_grows_with_the_multiplier_and_calibration_finds_the_crossing():
    cfg = dict(load_config("jump"), threads=1)
    r = assist_alone(cfg, [0.4, 1.0, 2.0], reps=4)
    assert r["x"][0] < r["x"][1] < r["x"][2]
    assert r["margin"][0] < 0.0 < r["margin"][2]
    cal = calibrate_scale(cfg, lo=0.5, hi=2.0, points=6, rounds=2, reps=4)
    # f_jump(h) is the analytic answer for a free mass: the measured multiplier is close to 1
    assert 0.75 < cal["scale"] < 1.15
    below = assist_alone(cfg, [cal["scale"] * 0.8], reps=4)["margin"][0]
    assert below < 0.0


def test_auto_magnitude_is_resolved_once_into_the_config():
    cfg = dict(load_config("jump"), threads=1)
    cfg["assist"] = {"auto_magnitude": {"lo": 0.5, "hi": 2.0, "points": 4, "rounds": 1, "reps": 2}}
    resolve_auto_magnitude(cfg, verbose=False)
    scale = cfg["assist"]["scale"]
    assert 0.5 <= scale <= 2.0 and cfg["assist"]["calibration"]["scale"] == pytest.approx(scale, abs=1e-4)
    assert task_for(cfg).assist.scale == scale
    resolve_auto_magnitude(cfg, verbose=False)  # already resolved: unchanged, no new sweep
    assert cfg["assist"]["scale"] == scale


def test_calibration_refuses_an_assist_that_cannot_do_the_task():
    cfg = dict(load_config("backflip"), threads=1)
    with pytest.raises(RuntimeError, match="does not reach the target"):
        calibrate_scale(cfg, lo=0.1, hi=0.3, points=3, rounds=1, reps=2)


# ------------------------------------------------------- curriculum schedule
def test_margin_schedule_steps_with_the_success_margin_and_loses_the_floor():
    paper = AdaptiveCurriculum(zeta=0.6, eps=0.01)
    margin = AdaptiveCurriculum(zeta=0.6, eps=0.01, schedule="margin", margin_gain=4.0)
    paper.update(0.6)
    margin.update(0.6)
    assert margin.alpha == pytest.approx(paper.alpha) == pytest.approx(0.99)  # at the threshold: the paper's step
    margin.update(0.8)  # half way to 1: eps * (1 + 4 * 0.5)
    assert margin.alpha == pytest.approx(0.99 - 0.03)
    margin.update(0.5)  # below the threshold: no step
    assert margin.alpha == pytest.approx(0.96)
    fresh, n = AdaptiveCurriculum(eps=0.01, schedule="margin"), 0
    while not fresh.finished:
        fresh.update(1.0)
        n += 1
    assert n == 20  # the paper's schedule needs 100 successful iterations
    with pytest.raises(ValueError, match="schedule"):
        AdaptiveCurriculum(schedule="fast")


def test_margin_schedule_state_round_trips_through_a_checkpoint_dict():
    c = AdaptiveCurriculum(schedule="margin")
    for sr in (0.7, 0.9, 1.0):
        c.update(sr)
    d = AdaptiveCurriculum()
    d.load_state_dict(json.loads(json.dumps(c.state_dict())))
    assert d.schedule == "margin" and d.alpha == pytest.approx(c.alpha) and d.stage == 3


def test_early_stop_needs_alpha_zero_and_a_streak():
    stop = early_stop_rule({"early_stop": {"success_rate": 0.8, "iterations": 3}})
    rows = [
        {"alpha": 0.01, "success_rate": 1.0},
        {"alpha": 0.0, "success_rate": 0.9},
        {"alpha": 0.0, "success_rate": ""},
        {"alpha": 0.0, "success_rate": 0.85},
        {"alpha": 0.0, "success_rate": 0.8},
        {"alpha": 0.0, "success_rate": 0.95},
    ]
    assert [stop(r) for r in rows] == [False, False, False, False, False, True]
    assert early_stop_rule({}) is None


def test_an_early_stopped_run_is_not_trained_further_on_resume(tmp_path):
    from efgcl_train.train import train

    cfg = load_config("jump")
    cfg.update(method="baseline", threads=1, early_stop={"success_rate": 0.0, "iterations": 2})
    cfg["env"]["num_envs"] = 16
    cfg["runner"].update(num_steps_per_env=25, save_interval=5)
    cfg["curriculum"]["min_episodes"] = 1
    runner = train(cfg, str(tmp_path), max_iterations=30)
    # the first counted episodes end within 200 steps (8 iterations): then two iterations of the streak
    assert 2 <= runner.iteration <= 10
    marker = json.loads((tmp_path / "early_stop.json").read_text())
    assert marker["iteration"] == runner.iteration
    again = train(cfg, str(tmp_path), max_iterations=30)
    assert again.iteration == runner.iteration


# ------------------------------------------------------------------- studies
def test_study_runs_commands_and_queue_order(tmp_path):
    spec_path = tmp_path / "s.yaml"
    spec_path.write_text(
        "task: backflip\nout: OUT\niterations: 40\nseeds: [0, 1]\nset: {early_stop: {success_rate: 0.8, iterations: 5}}\n"
        "variants:\n  a: {set: {assist.links: [FL_thigh, FR_thigh], assist.force_z: 310}}\n"
        "  b: {set: {method: baseline}, seeds: [2]}\n  shared: {out: OTHER, run_name: a, seeds: [0]}\n"
    )
    spec = load_study(str(spec_path))
    runs = runs_of(spec)
    assert [(r["variant"], r["seed"], str(r["dir"])) for r in runs] == [
        ("a", 0, "OUT/a_s0"),
        ("a", 1, "OUT/a_s1"),
        ("b", 2, "OUT/b_s2"),
        ("shared", 0, "OTHER/a_s0"),
    ]
    # the train command's overrides parse back into the same config values
    cmd = train_command(spec, runs[0])
    cfg = load_config("backflip")
    for i, item in enumerate(cmd):
        if item == "--set":
            set_override(cfg, cmd[i + 1])
    assert cfg["assist"] == {"links": ["FL_thigh", "FR_thigh"], "force_z": 310}
    assert cfg["early_stop"] == {"success_rate": 0.8, "iterations": 5} and cfg["threads"] == 1
    # --only is the queue's order; a STUDY: prefix restricts to that study
    only = ["b_s2", "s:a_s1", "other:a_s0"]
    assert [_rank(spec, r, only) for r in runs] == [None, 1, 0, None]


def _fake_run(folder, method, alphas, successes):
    """A finished run folder: config, metrics, empty checkpoints every 20 iterations and a filled evaluation
    cache (so report() reads the cache and loads no weights)."""
    folder.mkdir(parents=True)
    cfg = load_config("backflip")
    cfg["method"] = method
    (folder / "config.json").write_text(json.dumps(cfg))
    n = len(alphas)
    rows = ["iteration,wall_s,alpha,success_rate"] + [f"{i + 1},{2.0 * (i + 1)},{a},0.5" for i, a in enumerate(alphas)]
    (folder / "metrics.csv").write_text("\n".join(rows) + "\n")
    cache = []
    for it, rate in zip(range(20, n + 1, 20), successes):
        (folder / f"model_{it}.pt").write_bytes(b"")
        cache.append(
            {
                "iteration": it,
                "episodes": 200,
                "success_rate": rate,
                "fall_rate": 0.0,
                "train_alpha": 0.0,
                "mean_x": 6.0 * rate,
            }
        )
    (folder / "study_eval.json").write_text(json.dumps(cache))


def test_report_counts_seeds_that_reach_the_threshold_and_plots_outcomes(tmp_path):
    out = tmp_path / "out"
    spec_path = tmp_path / "s.yaml"
    spec_path.write_text(
        f"task: backflip\nout: {out}\niterations: 60\nseeds: [0, 1]\n"
        "eval: {every: 20, episodes: 100, final_episodes: 200, seed: 999, threshold: 0.8}\n"
        "variants:\n  efgcl: {set: {method: efgcl}}\n  baseline: {set: {method: baseline}}\n"
    )
    spec = load_study(str(spec_path))
    ramp = list(np.linspace(1.0, 0.0, 40)) + [0.0] * 20  # alpha reaches 0 at iteration 40
    _fake_run(out / "efgcl_s0", "efgcl", ramp, [0.1, 0.85, 0.9])
    _fake_run(out / "efgcl_s1", "efgcl", ramp, [0.0, 0.5, 0.95])
    _fake_run(out / "baseline_s0", "baseline", [1.0] * 60, [0.0, 0.0, 0.0])
    _fake_run(out / "baseline_s1", "baseline", [1.0] * 60, [0.0, 0.02, 0.0])
    summary = report(spec)
    efgcl, base = summary["variants"]["efgcl"], summary["variants"]["baseline"]
    assert efgcl["reached"] == 2 and efgcl["mean_iters_to_80"] == 50.0 and efgcl["std_iters_to_80"] == 10.0
    assert efgcl["mean_final_success"] == pytest.approx(0.925)
    assert base["reached"] == 0 and base["mean_iters_to_80"] is None
    runs = {f"{r['variant']}_s{r['seed']}": r for r in summary["runs"]}
    assert runs["efgcl_s0"]["alpha_zero_at"] == 40 and runs["efgcl_s0"]["wall_s_to_80"] == 80.0
    assert runs["baseline_s1"]["alpha_zero_at"] is None and runs["baseline_s1"]["best_iteration"] == 40
    table = (out / "summary.md").read_text()
    assert "| efgcl | [0, 1] | 2/2 | 50 +- 10 |" in table and "| baseline | [0, 1] | 0/2 | - |" in table
    from PIL import Image

    for name in ("s.png", "s_outcomes.png"):
        assert Image.open(out / name).size[0] > 500


# -------------------------------------------------------------- evaluation
def test_evaluation_episodes_come_from_the_evaluation_seed_not_the_checkpoint():
    torch.set_num_threads(1)
    commands = []
    for seed in (1, 1, 2):
        env, policy, _ = load_teacher(str(repo_root() / "policies" / "jump_teacher.pt"), 6, seed)
        commands.append(run_episodes(env, policy)["command"])
    np.testing.assert_array_equal(commands[0], commands[1])
    assert not np.allclose(commands[0], commands[2])


# ------------------------------------------------- value analysis, renders
def test_value_analysis_reads_the_critic_along_a_successful_reference(tmp_path):
    import shutil

    from efgcl_train.value_analysis import checkpoint_values, record_reference

    torch.set_num_threads(1)
    teacher = repo_root() / "policies" / "jump_teacher.pt"
    ref = record_reference(str(teacher), command=0.25)
    assert abs(ref["x"] - 0.25) < 0.1 and len(ref["policy"]) == 100  # a full 2 s episode at 50 Hz
    for it in (10, 20):
        shutil.copy(teacher, tmp_path / f"model_{it}.pt")
    v = checkpoint_values(tmp_path, ref, [10, 20])
    assert v[10].shape == (100,) and np.all(np.isfinite(v[10]))
    np.testing.assert_array_equal(v[10], v[20])  # the same weights read the same values
    assert np.ptp(v[10]) > 0.0  # and the values change along the motion


def test_render_writes_an_animated_gif_and_a_strip(tmp_path):
    from PIL import Image

    from efgcl_train import render

    torch.set_num_threads(1)
    rec = render.record(str(repo_root() / "policies" / "jump_teacher.pt"), command=0.2, height=96, width=128, every=10)
    assert rec["success"] and len(rec["frames"]) == 10 and rec["frames"][0].shape == (96, 128, 3)
    render.save_gif(rec["frames"], tmp_path / "jump.gif", fps=5)
    render.save_strip(rec, tmp_path / "jump_strip.png", count=4)
    gif = Image.open(tmp_path / "jump.gif")
    assert gif.n_frames == 10
    assert Image.open(tmp_path / "jump_strip.png").size[0] > 300


def test_resume_drops_metrics_rows_logged_after_the_last_checkpoint(tmp_path):
    from efgcl_train.train import train

    cfg = load_config("jump")
    cfg.update(threads=1)
    cfg["env"]["num_envs"] = 16
    cfg["runner"].update(num_steps_per_env=8, save_interval=1)
    train(cfg, str(tmp_path), max_iterations=2)
    metrics = tmp_path / "metrics.csv"
    row2 = metrics.read_text().splitlines()[-1]
    with open(metrics, "a") as f:  # a run killed after logging iteration 3 but before its checkpoint
        f.write("3" + row2[row2.index(",") :] + "\n")
    train(cfg, str(tmp_path), max_iterations=4)
    iterations = [int(line.split(",")[0]) for line in metrics.read_text().splitlines()[1:]]
    assert iterations == [1, 2, 3, 4]
