"""Actor shapes, PIC critic permutation invariance (and the MADDPG critic's lack of it)."""
import pytest
import torch

from lgpf_policy.networks import MLPCritic, PICCritic, Actor, gumbel_sigmoid, gumbel_softmax, soft_update


def test_actor_shapes_and_actions_are_probabilities():
    torch.manual_seed(0)
    actor = Actor(obs_dim=24)
    obs = torch.randn(7, 10, 24)
    probs, logits = actor(obs)
    assert probs.shape == (7, 10, 5) and logits.shape == (7, 10, 5)
    assert torch.allclose(probs.sum(-1), torch.ones(7, 10), atol=1e-6)
    explore, _ = actor(obs, explore=True)
    assert explore.shape == (7, 10, 5) and (explore >= 0).all() and (explore <= 1).all()
    assert not torch.allclose(explore, probs)  # Gumbel noise changes the action
    assert [p.shape for p in actor.parameters()] == [(128, 24), (128,), (128, 128), (128,), (5, 128), (5,)]


def test_actor_rejects_wrong_observation_size():
    actor = Actor(obs_dim=24)
    try:
        actor(torch.zeros(3, 20))
    except ValueError as e:
        assert "24" in str(e)
    else:
        raise AssertionError("no error on a 20-value observation")


def test_gumbel_softmax_follows_the_logits():
    torch.manual_seed(0)
    logits = torch.tensor([[3.0, 0.0, 0.0, 0.0, 0.0]]).expand(20000, 5)
    picks = gumbel_softmax(logits).argmax(-1)
    # argmax of logits + Gumbel noise is a sample of softmax(logits): P(0) = e^3 / (e^3 + 4)
    p0 = torch.exp(torch.tensor(3.0)) / (torch.exp(torch.tensor(3.0)) + 4)
    assert abs((picks == 0).float().mean() - p0) < 0.02


def test_the_noise_scale_scales_the_exploration_noise():
    torch.manual_seed(0)
    logits = torch.full((20000, 5), 0.5)
    assert torch.allclose(gumbel_sigmoid(logits, noise_scale=0.0), torch.sigmoid(logits))
    assert torch.allclose(gumbel_softmax(logits, noise_scale=0.0), torch.softmax(logits, -1))
    spread = [gumbel_sigmoid(logits, noise_scale=s).std().item() for s in (0.3, 1.0)]
    assert 0.1 < spread[0] < 0.5 * spread[1], spread


@pytest.mark.parametrize("layers, pool", [("authors", "max"), ("mean", "max"), ("mean", "mean")])
def test_pic_critic_is_permutation_invariant(layers, pool):
    torch.manual_seed(0)
    critic = PICCritic(obs_dim=24, layers=layers, pool=pool)
    # random weights of a normal scale, so the test sees more than the head's bias
    for p in critic.parameters():
        torch.nn.init.normal_(p, std=0.5)
    obs, act = torch.randn(16, 10, 24), torch.rand(16, 10, 5)
    q = critic(obs, act)
    assert q.shape == (16,)
    assert q.std() > 1e-3
    for _ in range(5):
        perm = torch.randperm(10)
        assert torch.allclose(critic(obs[:, perm], act[:, perm]), q, rtol=1e-5, atol=1e-5)
    # the action matters, and the critic serves any number of robots
    assert not torch.allclose(critic(obs, torch.rand(16, 10, 5)), q)
    assert critic(torch.randn(4, 30, 24), torch.rand(4, 30, 5)).shape == (4,)


def test_mean_pic_layers_keep_one_feature_scale_across_robot_counts():
    # the authors' layers divide by N twice, so the same critic's Q varies ~N^2 times less at N = 30 than at
    # N = 3; the 'mean' layers keep it within a small factor
    torch.manual_seed(0)
    spreads = {}
    for layers in ("authors", "mean"):
        critic = PICCritic(obs_dim=8, hidden=32, layers=layers)
        spreads[layers] = [critic(torch.randn(512, n, 8), torch.rand(512, n, 5)).std().item() for n in (3, 30)]
    authors, mean = (s[0] / s[1] for s in (spreads["authors"], spreads["mean"]))
    assert authors > 20 and 0.3 < mean < 3, spreads
    with pytest.raises(ValueError, match="PIC layers"):
        PICCritic(obs_dim=8, layers="sum")


def test_mean_pooling_spreads_the_q_gradient_over_the_robots():
    from lgpf_policy.networks import make_critic
    spread = {"max": [], "mean": []}
    for seed in range(3):
        for pool in spread:
            torch.manual_seed(seed)
            critic = make_critic("pic", 8, 10, hidden=16, pic_layers="mean", pic_pool=pool)
            assert critic.pool == pool
            act = torch.rand(1, 10, 5, requires_grad=True)
            critic(torch.randn(1, 10, 8), act).sum().backward()
            norms = act.grad.norm(dim=-1)[0]
            spread[pool].append((norms.max() / norms.median()).item())
    # max pooling: a robot reaches a pooled feature through its own node only where it holds the maximum
    assert all(m > 1.5 * n for m, n in zip(spread["max"], spread["mean"])), spread


def test_maddpg_critic_depends_on_the_order():
    torch.manual_seed(0)
    critic = MLPCritic(obs_dim=24, num_robots=10)
    obs, act = torch.randn(16, 10, 24), torch.rand(16, 10, 5)
    perm = torch.tensor([1, 0, 2, 3, 4, 5, 6, 7, 8, 9])
    assert not torch.allclose(critic(obs[:, perm], act[:, perm]), critic(obs, act))


def test_soft_update_moves_target_by_tau():
    a, b = torch.nn.Linear(2, 2), torch.nn.Linear(2, 2)
    before = b.weight.detach().clone()
    soft_update(b, a, 0.25)
    assert torch.allclose(b.weight, 0.75 * before + 0.25 * a.weight)
