import dataclasses

import numpy as np
import pytest

from safeland.agents import JustLandAgent, RandomDownAgent
from safeland.config import EnvConfig, EvaluationConfig
from safeland.envs import LandingEnv
from safeland.evaluation import evaluate, evaluation_seeds
from safeland.plots import figures

pytest.importorskip("matplotlib")


@pytest.fixture(scope="module")
def result():
    cfg = EnvConfig().replace(task__max_steps=40)
    return evaluate(RandomDownAgent(), cfg, EvaluationConfig(episodes=12, seed=3), progress=False)


def _summary(agent, k, n):
    from safeland.evaluation.stats import wilson_interval

    return {"agent": agent, "successes": k, "episodes": n, "ci95": list(wilson_interval(k, n))}


def test_success_bars_are_the_counts_with_wilson_error_bars(tmp_path):
    summaries = [_summary("a", 0, 50), _summary("b", 13, 50), _summary("c", 50, 50)]
    fig = figures.draw_success_bars(summaries)
    ax = fig.axes[0]
    heights = [p.get_height() for p in ax.patches]
    assert heights == [0, 13, 50]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["a", "b", "c"]
    from matplotlib.container import ErrorbarContainer

    (bars,) = [c for c in ax.containers if isinstance(c, ErrorbarContainer)]
    segments = bars.lines[2][0].get_segments()  # one vertical error bar per agent
    for seg, s in zip(segments, summaries, strict=True):
        lo, hi = sorted(seg[:, 1])
        assert lo == pytest.approx(s["ci95"][0] * 50) and hi == pytest.approx(s["ci95"][1] * 50)
    path = figures.success_bars_figure(summaries, tmp_path / "s.png")
    assert path.stat().st_size > 1000 and path.read_bytes()[:4] == b"\x89PNG"


def test_reward_per_step_draws_ten_episodes_from_the_data(result, tmp_path):
    fig = figures.draw_reward_per_step(result)
    lines = fig.axes[0].get_lines()
    assert len(lines) == 10
    for k, line in enumerate(lines):
        np.testing.assert_array_equal(line.get_ydata(), result.trajectory(k)["reward"])
    assert figures.reward_per_step_figure(result, tmp_path / "r.png").stat().st_size > 1000


def test_reward_surface_points_and_trajectory_are_the_episode(result, tmp_path):
    k = 2
    fig = figures.draw_reward_surface(result, k)
    t = result.trajectory(k)
    l, h, r = figures.reward_points(result, k)  # the red points
    np.testing.assert_allclose(l, t["landable_fraction"])
    np.testing.assert_allclose(h, t["z"] / result.config.reward.height_scale)
    np.testing.assert_allclose(r, t["reward_fov"] + t["reward_height"])
    (points,) = [c for c in fig.axes[0].collections if c.get_label() == "episode rewards"]
    np.testing.assert_allclose(points.get_offsets(), np.stack([l, h], 1))  # before drawing
    x, y, z = fig.axes[1].get_lines()[0].get_data_3d()
    np.testing.assert_allclose(np.stack([x, y, z], 1), result.path(k))
    rw = result.config.reward
    assert figures.reward_surface(rw, 1.0, 0.0) == pytest.approx(
        rw.c_fov * (np.tanh(np.pi / 9) + np.tanh(np.pi / 4))
    )
    assert figures.reward_surface_figure(result, k, tmp_path / "f.png").stat().st_size > 1000


def test_video_frames_rerender_the_recorded_poses(tmp_path):
    import imageio.v2 as imageio

    r = evaluate(JustLandAgent(), EnvConfig(), EvaluationConfig(episodes=1, seed=11),
                 progress=False)  # fmt: skip
    path = figures.episode_video(r, 0, tmp_path / "e.gif")
    frames = imageio.mimread(path)
    assert len(frames) == r.episodes["steps"][0] + 1
    env = LandingEnv(render_mode="rgb_array")
    obs, _ = env.reset(seed=int(evaluation_seeds(11, 1)[0]))
    first = figures.episode_frames(r, 0)[0]
    cam = np.repeat(np.repeat(np.transpose(obs["image"], (1, 2, 0)), 4, 0), 4, 1)
    np.testing.assert_array_equal(first[:, :256], cam)
    np.testing.assert_array_equal(first[:, 256:], env.render())


SET = dict(scene__name="urban:1000-1004", scene__texels_per_metre=4.0, task__max_steps=30)


def _floor(fig):
    (floor,) = [c for c in fig.axes[1].collections if type(c).__name__ == "Poly3DCollection"]
    return floor.get_facecolor()


def test_a_scene_set_result_is_drawn_over_each_episodes_recorded_scene(tmp_path):
    from safeland.evaluation import write_result
    from safeland.plots import plot_directory

    cfg = EnvConfig().replace(**SET)
    r = evaluate(JustLandAgent(), cfg, EvaluationConfig(episodes=5, seed=0), progress=False)
    scenes = [str(s) for s in r.episodes["scene"]]
    j, k = next((j, k) for j in range(5) for k in range(5) if scenes[j] != scenes[k])
    for e in (j, k):
        # The floor a result naming only this episode's scene gets is the episode's floor.
        alone = dataclasses.replace(r, config=cfg.replace(scene__name=scenes[e]))
        np.testing.assert_array_equal(_floor(figures.draw_reward_surface(r, e)),
                                      _floor(figures.draw_reward_surface(alone, e)))  # fmt: skip
        env = LandingEnv(cfg, render_mode="rgb_array")
        env.reset(seed=int(r.episodes["seed"][e]))
        assert env.core.scene_name[0] == scenes[e]
        np.testing.assert_array_equal(figures.episode_frames(r, e)[0][:, 256:], env.render())
    assert not np.array_equal(_floor(figures.draw_reward_surface(r, j)),
                              _floor(figures.draw_reward_surface(r, k)))  # fmt: skip
    out = write_result(r, tmp_path / "set")
    assert len(plot_directory(out)) == 4


def test_an_engine_result_has_no_floor_no_video_and_says_so(tmp_path, engine_double):
    from safeland.evaluation import read_result, write_result
    from safeland.plots import plot_directory

    cfg = EnvConfig().replace(**SET)
    ev = EvaluationConfig(episodes=2, seed=0, num_envs=2)
    r = evaluate(JustLandAgent(), cfg, ev, progress=False, backend=engine_double(cfg, 2))
    assert r.backend == "engine-double"
    assert np.all(np.isnan(r.episodes["touchdown_clearance"]))
    back = read_result(write_result(r, tmp_path / "engine"))
    assert back.backend == "engine-double"
    fig = figures.draw_reward_surface(back, 0)
    assert not any(type(c).__name__ == "Poly3DCollection" for c in fig.axes[1].collections)
    assert "engine-double run" in " ".join(t.get_text() for t in fig.axes[1].texts)
    with pytest.raises(ValueError, match="only builtin episodes can be re-rendered"):
        figures.episode_frames(back, 0)
    paths = plot_directory(tmp_path / "engine")
    assert sorted(p.name for p in paths) == ["reward_per_step.png", "reward_surface.png",
                                             "success.png"]  # fmt: skip
