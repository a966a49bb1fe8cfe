import numpy as np
import pytest

from safeland.agents import ExplicitLSDAgent
from safeland.agents.explicit_lsd import landing_target
from safeland.config import EnvConfig, EvaluationConfig, MotionConfig
from safeland.envs import LandingEnv
from safeland.sim.motion import LATTICE


def _act(mask, z, yaw=None):
    mask = np.asarray(mask, np.float32)[None]
    obs = {"image": np.zeros((1, 3) + mask.shape[1:], np.uint8), "altitude": [[z]],
           "safe_mask": mask}  # fmt: skip
    agent = ExplicitLSDAgent()
    if yaw is not None:  # world-frame moves, the heading in the geofence observation
        obs["geofence"] = np.array([[0.0, 0.0, np.cos(yaw), np.sin(yaw)]], np.float32)
        agent = ExplicitLSDAgent(motion=MotionConfig(action_frame="world"))
    a, _ = agent.predict(obs)
    return tuple(LATTICE[a[0]])


def test_target_is_the_safe_point_farthest_from_unsafe_ground():
    safe = np.zeros((1, 21, 21), bool)
    safe[0, 2:19, 10:21] = True  # right half safe, centre of its inscribed area: col 15
    row, col = landing_target(safe, tie_pixels=0.0)
    assert row[0] == 10 and col[0] == 15  # 6 px from the unsafe column 9 and the border
    row, col = landing_target(safe)  # within one pixel of the best, nearest the centre
    assert row[0] == 10 and col[0] == 14
    assert landing_target(np.zeros((2, 8, 8), bool))[0].tolist() == [-1, -1]


def test_moves_toward_safe_ground_and_descends_over_it():
    right = np.zeros((64, 64))
    right[:, 40:] = 1.0  # safe ground in the right of the image, i.e. body +x
    assert _act(right, 10.0) == (1, 0, 0)  # far off: move, hold altitude
    top = np.zeros((64, 64))
    top[:30, 20:44] = 1.0  # safe ground up in the image, i.e. body +y, near the centre
    assert _act(top, 10.0) == (0, 1, -1)  # target in the central half: move and descend
    assert _act(np.ones((64, 64)), 3.0) == (0, 0, -1)  # all safe: straight down


def test_climbs_when_nothing_safe_is_in_view_but_not_through_the_ceiling():
    assert _act(np.zeros((64, 64)), 10.0) == (0, 0, 1)
    assert _act(np.zeros((64, 64)), 24.9) == (0, 0, 0)


def test_needs_the_safe_mask():
    agent = ExplicitLSDAgent.from_config(EnvConfig())
    assert agent.needs_safe_mask
    with pytest.raises(ValueError, match="observe_safe_mask=True"):
        agent.predict({"image": np.zeros((1, 3, 64, 64)), "altitude": [[3.0]]})


def test_lands_safely_from_a_start_over_unsafe_ground():
    env = LandingEnv(observe_safe_mask=True)
    obs, info = env.reset(options={"pose": (-7.5, -12.5, 8.0, 0.3)})  # centre of a red cell
    assert info["landable_fraction"] < 0.5
    agent = ExplicitLSDAgent.from_config(env.config)
    done = False
    while not done:
        action, _ = agent.predict(obs)
        obs, _, terminated, truncated, info = env.step(int(action))
        done = terminated or truncated
    assert info["outcome"] == "success" and info["landable_fraction"] > 0.99


def test_world_frame_moves_turn_the_image_offset_by_the_heading():
    right = np.zeros((64, 64))
    right[:, 40:] = 1.0  # safe ground at image right, i.e. body +x
    assert _act(right, 10.0, yaw=0.0) == (1, 0, 0)  # body +x is world +x
    assert _act(right, 10.0, yaw=np.pi / 2) == (0, 1, 0)  # ... is world +y
    assert _act(right, 10.0, yaw=np.pi) == (-1, 0, 0)
    assert _act(right, 10.0, yaw=np.radians(225)) == (-1, -1, 0)  # diagonal
    assert _act(np.ones((64, 64)), 3.0, yaw=1.0) == (0, 0, -1)


def test_world_frame_needs_the_heading():
    world = EnvConfig().replace(motion__action_frame="world")
    agent = ExplicitLSDAgent.from_config(world)
    assert agent.needs_geofence and not ExplicitLSDAgent.from_config(EnvConfig()).needs_geofence
    obs = {"image": np.zeros((1, 3, 8, 8)), "altitude": [[3.0]], "safe_mask": np.ones((1, 8, 8))}
    with pytest.raises(ValueError, match="observe_geofence=True"):
        agent.predict(obs)


@pytest.mark.parametrize("frame", ["body", "world"])
def test_lands_every_episode_in_either_action_frame(frame):
    from safeland.evaluation import evaluate

    cfg = EnvConfig().replace(motion__action_frame=frame)
    result = evaluate(ExplicitLSDAgent.from_config(cfg), cfg, EvaluationConfig(episodes=16),
                      progress=False)  # fmt: skip
    assert result.config.task.observe_geofence == (frame == "world")  # switched on for it
    assert result.summary()["successes"] == 16


@pytest.mark.parametrize("fence", [15.0, None], ids=["fenced", "photo-as-is"])
def test_never_targets_safe_ground_beyond_the_walls(past_the_walls_scene, fence):
    """Most safe ground of this scene lies past the walls; only four patches are inside."""
    from safeland.evaluation import evaluate

    cfg = EnvConfig().replace(scene__name=str(past_the_walls_scene), scene__fence=fence)
    result = evaluate(ExplicitLSDAgent.from_config(cfg), cfg, EvaluationConfig(episodes=16),
                      progress=False)  # fmt: skip
    assert result.summary()["outcomes"]["collision"] == 0
    assert result.summary()["successes"] == 16


def _observation(mask, z):
    mask = np.asarray(mask, np.float32)
    return {"image": np.zeros((len(mask), 3) + mask.shape[1:], np.uint8),
            "altitude": np.full((len(mask), 1), z), "safe_mask": mask}  # fmt: skip


def test_out_of_patience_it_commits_to_land_and_lowers_its_level():
    faint = np.zeros((2, 64, 64))
    faint[:, :, 40:] = 0.32  # ground at image right rated 0.32: below the level of 0.5
    agent = ExplicitLSDAgent(patience=3)
    top = _observation(faint, 24.9)  # at the ceiling, seeing nothing at 0.5: hovers
    state = None
    for waited in (1, 2, 3):
        actions, state = agent.predict(top, state=state)
        assert [tuple(LATTICE[a]) for a in actions] == [(0, 0, 0)] * 2
        assert state.tolist() == [[waited, 0.5]] * 2
    actions, state = agent.predict(top, state=state)  # out of patience: descends
    assert [tuple(LATTICE[a]) for a in actions] == [(0, 0, -1)] * 2
    assert np.allclose(state, [[3, 0.45]] * 2)  # ... lowering its level while it sees nothing
    for _ in range(3):
        actions, state = agent.predict(top, state=state, episode_start=np.array([False, True]))
    assert np.allclose(state[0], [3, 0.30])  # now the faint ground counts
    assert state[1].tolist() == [1, 0.5]  # a new episode starts patient again
    actions, state = agent.predict(top, state=state)
    assert tuple(LATTICE[actions[0]]) == (1, 0, -1)  # it steers for it as it descends
    assert np.allclose(state[0], [3, 0.30])  # it sees ground at its level: the level stays


def test_patience_counts_climbs_and_holds_but_not_descents():
    agent = ExplicitLSDAgent(patience=2)
    right = np.zeros((1, 64, 64))
    right[:, :, 40:] = 1.0  # safe, but not central: move, hold altitude
    _, state = agent.predict(_observation(right, 10.0))
    _, state = agent.predict(_observation(np.zeros((1, 64, 64)), 10.0), state=state)  # climb
    _, state = agent.predict(_observation(np.ones((1, 64, 64)), 10.0), state=state)  # descend
    assert state.tolist() == [[2, 0.5]]
    actions, _ = agent.predict(_observation(right, 10.0), state=state)
    assert tuple(LATTICE[actions[0]]) == (1, 0, -1)  # committed: moves and descends


def test_the_level_never_drops_below_min_level_and_act_alone_keeps_the_plain_rule():
    agent = ExplicitLSDAgent(patience=0, min_level=0.2, relax_per_step=0.25)
    top = _observation(np.zeros((1, 64, 64)), 24.9)
    _, state = agent.predict(top)
    _, state = agent.predict(top, state=state)
    assert state.tolist() == [[0, 0.2]]  # committed from the start: it only descends
    faint = _observation(np.full((1, 64, 64), 0.3), 24.9)
    assert tuple(LATTICE[agent.act(faint, 1)[0]]) == (0, 0, 0)  # stateless: hovers at 0.5
    single, _ = agent.predict({k: v[0] for k, v in faint.items()}, state=state)
    assert single.shape == () and tuple(LATTICE[single]) == (0, 0, -1)  # 0.3 >= 0.2
    plain = ExplicitLSDAgent(patience=None)
    assert plain.predict(faint)[1] is None  # the plain rule, stateless
    with pytest.raises(ValueError, match="min_level"):
        ExplicitLSDAgent(safe_level=0.5, min_level=0.6)
    with pytest.raises(ValueError, match="relax_per_step"):
        ExplicitLSDAgent(relax_per_step=-0.1)
    with pytest.raises(ValueError, match="patience"):
        ExplicitLSDAgent(patience=2.5)


def test_a_detector_that_rates_all_ground_low_still_lands():
    """The planner on a map that rates everything 0.3 (as a detector may rate unfamiliar
    ground) climbs to the ceiling; without bounded patience it hovers there until the time
    limit."""
    from safeland.evaluation import evaluate

    class Faint(ExplicitLSDAgent):
        needs_safe_mask = False

        def safe_map(self, observation):
            return np.full((len(observation["image"]), 16, 16), 0.3)

    cfg = EnvConfig()
    result = evaluate(Faint.from_config(cfg), cfg, EvaluationConfig(episodes=8), progress=False)
    assert result.summary()["outcomes"]["timeout"] == 0
    assert result.summary()["mean_steps"] < cfg.task.max_steps
    plain = Faint(patience=None)
    result = evaluate(plain, cfg, EvaluationConfig(episodes=8), progress=False)
    assert result.summary()["outcomes"]["timeout"] == 8
