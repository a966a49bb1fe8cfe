import numpy as np
import pytest

from safeland.agents import Agent, ExplicitLSDAgent, JustLandAgent, make_agent, with_patience
from safeland.agents.patience import PatientAgent, descending, does_not_descend
from safeland.config import ConfigError, EnvConfig, EvaluationConfig
from safeland.evaluation import evaluate
from safeland.sim.motion import LATTICE, STATIONARY_ACTION


class Hover(Agent):
    """Holds its position and altitude for ever, as a policy cycling on unfamiliar ground."""

    name = "hover"

    def act(self, observation, n):
        return np.full(n, STATIONARY_ACTION)


class Drift(Agent):
    """Moves east and climbs: a move to keep once its patience runs out."""

    name = "drift"

    def act(self, observation, n):
        return np.full(n, 9 * 2 + 3 * 1 + 2)  # (1, 0, +1)


def _observation(n=1):
    return {"image": np.zeros((n, 3, 8, 8), np.uint8), "altitude": np.full((n, 1), 10.0)}


def test_descending_keeps_the_horizontal_move_of_every_action():
    actions = np.arange(27)
    down = descending(actions)
    assert (LATTICE[down][:, :2] == LATTICE[actions][:, :2]).all()
    assert (LATTICE[down][:, 2] == -1).all()
    assert does_not_descend(actions).tolist() == (LATTICE[:, 2] >= 0).tolist()


def test_a_patient_agent_descends_once_its_patience_runs_out():
    agent = PatientAgent(Drift(), patience=3)
    state = None
    moves = []
    for _ in range(5):
        actions, state = agent.predict(_observation(2), state=state)
        moves.append(tuple(LATTICE[actions[0]]))
    assert moves == [(1, 0, 1)] * 3 + [(1, 0, -1)] * 2  # east and up, then east and down
    assert state[1].tolist() == [3, 3]  # descents do not count
    actions, state = agent.predict(_observation(2), state=state,
                                   episode_start=np.array([True, False]))  # fmt: skip
    assert tuple(LATTICE[actions[0]]) == (1, 0, 1)  # a new episode starts patient again
    assert tuple(LATTICE[actions[1]]) == (1, 0, -1)
    single, _ = agent.predict({k: v[0] for k, v in _observation().items()}, state=state)
    assert single.shape == () and single.dtype == np.int64


def test_patience_turns_a_hovering_agents_timeouts_into_landings():
    cfg = EnvConfig()
    bare = evaluate(Hover(), cfg, EvaluationConfig(episodes=4), progress=False).summary()
    assert bare["outcomes"]["timeout"] == 4 and bare["patience"] is None
    ev = EvaluationConfig(episodes=4, patience=5)
    patient = evaluate(Hover(), cfg, ev, progress=False)
    summary = patient.summary()
    assert summary["outcomes"]["timeout"] == 0 and summary["patience"] == 5
    assert summary["agent"] == "hover"
    wrapped = evaluate(PatientAgent(Hover(), 5), cfg, EvaluationConfig(episodes=4),
                       progress=False).summary()  # fmt: skip
    assert wrapped["patience"] == 5 and wrapped["outcomes"] == summary["outcomes"]
    actions = patient.trajectory(0)["action"]
    assert (actions[:5] == STATIONARY_ACTION).all() and (LATTICE[actions[5:], 2] == -1).all()


def test_with_patience_sets_the_planners_own_and_wraps_the_rest():
    planner = ExplicitLSDAgent()
    bounded = with_patience(planner, 7)
    assert isinstance(bounded, ExplicitLSDAgent) and bounded.patience == 7
    assert planner.patience == 60  # the agent passed in is left as it was
    assert with_patience(planner, None) is planner
    wrapped = with_patience(JustLandAgent(), 7)
    assert isinstance(wrapped, PatientAgent) and wrapped.name == "just-land"
    rewrapped = with_patience(wrapped, 9)
    assert rewrapped.patience == 9 and rewrapped.agent is wrapped.agent  # one bound, not two
    continuous = make_agent("just-land", EnvConfig().replace(motion__action_space="continuous"))
    with pytest.raises(ValueError, match="lattice agents"):
        with_patience(continuous, 7)
    with pytest.raises(ValueError, match="patience must be"):
        PatientAgent(Hover(), patience=-1)


def test_patience_off_lifts_every_bound():
    planner = ExplicitLSDAgent()
    unbounded = with_patience(planner, "off")
    assert isinstance(unbounded, ExplicitLSDAgent) and unbounded.patience is None
    assert planner.patience == 60
    wrapped = PatientAgent(Hover(), 5)
    assert with_patience(wrapped, "off") is wrapped.agent
    hover = Hover()
    assert with_patience(hover, "off") is hover
    assert EvaluationConfig(patience="off").patience == "off"
    summary = evaluate(wrapped, EnvConfig(), EvaluationConfig(episodes=2, patience="off"),
                       progress=False).summary()  # fmt: skip
    assert summary["patience"] == "off" and summary["outcomes"]["timeout"] == 2
    continuous = make_agent("just-land", EnvConfig().replace(motion__action_space="continuous"))
    assert with_patience(continuous, "off") is continuous  # nothing to lift


@pytest.mark.parametrize("bad", [-1, 2.5, True, "60", "none"])
def test_evaluation_patience_is_checked(bad):
    with pytest.raises(ConfigError, match="EvaluationConfig.patience"):
        EvaluationConfig(patience=bad)
