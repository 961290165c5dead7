"""The bench's comparisons compute what they claim: the PyTorch twin of the agent gives the
library's losses and gradients on the same rollout, and the pseudo-likelihood is exact."""

import itertools

import numpy as np
import pytest

from benchmarks.against import pseudo_likelihood, rbm_fit_pair, rbm_seed_sweep
from hrl_from_scratch.agents.actor_critic import gradients, predictor_step
from hrl_from_scratch.agents.config import Config
from hrl_from_scratch.agents.curriculum import Schedule
from hrl_from_scratch.agents.rollout import collect
from hrl_from_scratch.agents.trainer import wasted
from hrl_from_scratch.envs.taxi_rules import sample_layout


@pytest.mark.parametrize("z_penalty", [0.0, 0.5])
def test_torch_twin_has_the_libraries_gradients(z_penalty):
    """The default recipe (peepholes, the telescoping segment critic, the indicators' cost),
    with the intrinsic reward on and the cost large enough to matter."""
    torch = pytest.importorskip("torch")
    from benchmarks.torch_agent import TorchAgent

    config = Config.preset("default", num_agents=6, hidden_sizes=(4, 3), intrinsic_c=0.05,
                           noop_penalty=0.05, z_penalty=z_penalty)
    twin = TorchAgent(config, Schedule.fixed(7), seed=3)
    agent, predictor = twin.trainer.agent, twin.trainer.predictor
    rng = np.random.default_rng(5)
    layouts = [sample_layout(rng, 7, "on_base", 0.2) for _ in range(6)]
    ro = collect(agent, config, layouts, rng, eps=0.3)
    l_p, g_p, err = predictor_step(predictor, ro)
    idle = wasted(ro.oracle, ro.actions, ro.mask, ro.layouts)
    assert idle.any()
    r_prime = ro.rewards + config.intrinsic_c * err - config.noop_penalty * idle
    losses, g, _ = gradients(agent, ro, config, r_prime)
    fields = ("x", "actions", "rewards", "obs_next", "term", "end", "mask", "layouts")
    loss, l_pred = twin.losses({**{k: getattr(ro, k) for k in fields}, **ro.oracle})
    (loss + l_pred).backward()
    assert float(loss.detach()) == pytest.approx(sum(losses.values()), abs=1e-12)
    assert float(l_pred.detach()) == pytest.approx(l_p, abs=1e-12)
    for params, grads in ((twin.p, g), (twin.q, g_p)):
        assert set(params) == set(grads)
        for k in grads:
            np.testing.assert_allclose(params[k].grad.numpy(), grads[k], rtol=0, atol=1e-12)
    assert torch.get_num_threads() >= 1


def test_torch_twin_runs_updates_of_the_default_recipe():
    """TorchAgent.update on Config.preset("default") as the bench times it, the indicators'
    cost switched on from the second update."""
    pytest.importorskip("torch")
    from benchmarks.torch_agent import TorchAgent

    config = Config.preset("default", num_agents=4, hidden_sizes=(3, 2), z_penalty_start=4)
    twin = TorchAgent(config, Schedule.fixed(6), seed=0)
    for _ in range(2):
        ro = twin.update()
    assert twin.trainer.episodes == 8 and np.isfinite(ro["x"]).all()
    with pytest.raises(ValueError, match="config"):
        TorchAgent(Config.preset("dissertation"), Schedule.fixed(6))


def test_pseudo_likelihood_is_the_exact_conditional():
    """Against log p(v_i | v_-i) from the enumerated joint of a tiny RBM."""
    rng = np.random.default_rng(0)
    D, H = 4, 3
    W, a, b = rng.normal(size=(D, H)), rng.normal(size=D), rng.normal(size=H)
    states = np.array(list(itertools.product([0.0, 1.0], repeat=D)))
    logp = states @ a + np.logaddexp(0, b + states @ W).sum(axis=1)   # -F(v)
    v = states[[3, 9, 14]]
    want = []
    for row in v:
        total = 0.0
        for i in range(D):
            other = row.copy()
            other[i] = 1 - other[i]
            lp = logp[[int("".join(str(int(x)) for x in s), 2) for s in (row, other)]]
            total += lp[0] - np.logaddexp(lp[0], lp[1])
        want.append(total)
    assert pseudo_likelihood(W, a, b, v) == pytest.approx(np.mean(want), abs=1e-12)


def test_rbm_seed_sweep_pairs_the_fits_by_seed():
    pytest.importorskip("sklearn")
    sweep = rbm_seed_sweep(2)
    pairs = []
    for seed in range(2):
        ours, theirs, score = rbm_fit_pair(seed)
        pairs.append((score(*ours()), score(*theirs())))
    ours_pl, theirs_pl = np.array(pairs).T
    assert sweep["ours"] == pytest.approx(ours_pl.mean(), abs=1e-12)
    assert sweep["theirs"] == pytest.approx(theirs_pl.mean(), abs=1e-12)
    assert sweep["ours_minus_theirs"] == pytest.approx((ours_pl - theirs_pl).mean(), abs=1e-12)
    assert sweep["ours_better_seeds"] == int((ours_pl > theirs_pl).sum())
    assert ours_pl[0] != ours_pl[1]                    # the seed changes the fit
