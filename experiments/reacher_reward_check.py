"""Does the reward model learn Reacher's reward from teacher pairs of small-action segments?

  python experiments/reacher_reward_check.py [--policy random|init] [--epochs 200] [--raw-obs]
      [--env reacher|halfcheetah]

Rolls out 128 Reacher envs for 400 steps with Gaussian actions of std 0.3 (small, like the
initial policy of the paper preset), cuts 50-step segments, labels 400 random pairs by their
true returns (no teacher error), fits the paper preset's reward model to them with the
baseline's loss (Adam 3e-4, batch 128) and prints, after 10 / 50 / 200 epochs, its accuracy on
2000 fresh pairs and the correlation of its per-step reward with the true reward, with minus
the fingertip distance and with minus the control cost (200 held-out segments).
Also prints how often the control cost alone, and the distance alone, order the test pairs as
the true return does. ``--policy init`` rolls out the paper preset's initial PPO policy instead (its sampled actions:
means of order 1, std exp(-2)), i.e. the segments the first feedback session sees.
Prints the accuracy on the 400 training pairs too (over-fitting vs under-fitting). The reward
model sees the observations as the training program does: standardised by the labelled
segments' mean and std, or raw with ``--raw-obs``.
Results: experiments/archive/reacher-paper-5seeds/README.md,
experiments/archive/reacher-paper/README.md and experiments/results/reacher-obs-norm-cpu/README.md
(--policy init: raw 0.65, standardised 0.88).
"""
import argparse
import dataclasses
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import optax

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import envs  # noqa: E402
from envs.wrappers import wrap  # noqa: E402
from predilect_jax.core.highlights import Explanation  # noqa: E402
from predilect_jax.core.ppo import PPOParams  # noqa: E402
from predilect_jax.core.segments import Segments  # noqa: E402
from predilect_jax.core.normalize import RunningStats  # noqa: E402
from predilect_jax.core.train import (DynamicParams, QueryBuffer, TrainConfig, labelled_obs_stats,  # noqa: E402
                                 make_train)

ap = argparse.ArgumentParser()
ap.add_argument("--policy", choices=("random", "init", "mix"), default="random")
ap.add_argument("--env", choices=("reacher", "halfcheetah", "social_nav"), default="reacher",
                help="halfcheetah: the same check; its feature is the forward velocity; "
                     "social_nav: its feature is the distance to the star")
ap.add_argument("--labels", type=int, default=400, help="labelled training pairs")
ap.add_argument("--epochs", type=int, default=200)
ap.add_argument("--raw-obs", action="store_true",
                help="feed the reward model raw observations (--no-reward-obs-norm), not "
                     "standardised by the labelled segments' mean and std")
ARGS = ap.parse_args()
POLICY = ARGS.policy
L = 50
cfg = TrainConfig.from_preset(ARGS.env, "paper", method="baseline")
cfg = dataclasses.replace(cfg, pref=dataclasses.replace(cfg.pref, reward_obs_norm=not ARGS.raw_obs))
prog = make_train(cfg)
env = envs.make(ARGS.env); benv = wrap(env)
A = env.action_size
FEAT, SIGN = env.feature_names[0], env.feature_directions[0]  # SIGN * feature: higher is better
n, T = 128, 400
ppo_state = prog.ppo.init(jax.random.PRNGKey(7), PPOParams.from_config(cfg.ppo))
def step(state, k):
    if POLICY == "random":
        a = jnp.clip(0.3 * jax.random.normal(k, (n, A)), -1, 1)   # small random actions
    elif POLICY == "mix":  # social_nav: env i heads for the star with prob. i/n, else random
        ka, kb = jax.random.split(k)
        goal = state.obs[:, :2] / (jnp.linalg.norm(state.obs[:, :2], axis=-1, keepdims=True) + 1e-6)
        greedy = jnp.concatenate([goal, jnp.zeros((n, A - 2))], -1)
        rand = jax.random.uniform(ka, (n, A), minval=-1, maxval=1)
        a = jnp.where(jax.random.uniform(kb, (n, 1)) < jnp.arange(n)[:, None] / n, greedy, rand)
    else:
        mean, log_std, _ = prog.ppo.network.apply(
            ppo_state.params, ppo_state.obs_stats.normalize(state.obs))
        a = jnp.clip(mean + jnp.exp(log_std) * jax.random.normal(k, (n, A)), -1, 1)
    nxt = benv.step(state, a)
    return nxt, dict(obs=state.obs, action=a, true_reward=nxt.info["true_reward"], features=nxt.info["features"], restart=state.done)
@jax.jit
def roll(rng):
    k1, k2 = jax.random.split(rng)
    _, tr = jax.lax.scan(step, benv.reset(jax.random.split(k1, n)), jax.random.split(k2, T))
    return tr
t = time.time(); tr = jax.tree.map(np.asarray, roll(jax.random.PRNGKey(0))); print("rollout", time.time() - t)
# segments: cut each env's trajectory into T/L windows at random offsets -> [n*T/L, L]
segs = {k: v.swapaxes(0, 1).reshape((n * T // L, L) + v.shape[2:]) for k, v in tr.items()}
N = segs["obs"].shape[0]; print("segments", N)
o_mean, o_std = segs["obs"].reshape(-1, segs["obs"].shape[-1]).mean(0), segs["obs"].reshape(-1, segs["obs"].shape[-1]).std(0)
print("observation std per dimension", np.array2string(o_std, precision=2))
rng = np.random.default_rng(0)
def pairs(m):
    i = rng.integers(0, N, (m, 2))
    p = {k: v[i] for k, v in segs.items()}
    r = p["true_reward"].sum(-1)
    label = (r[:, 0] > r[:, 1]).astype(np.float32)
    return p, label
NL = ARGS.labels
train_p, train_l = pairs(NL); test_p, test_l = pairs(2000)
# how far each part of the reward alone orders the test pairs (what a model of it could reach)
R = test_p["true_reward"].sum(-1)
C = -(np.clip(test_p["action"], -1, 1) ** 2).sum(-1).sum(-1); D = SIGN * test_p["features"][..., 0].sum(-1)
agree = lambda x: np.mean((x[:, 0] > x[:, 1]) == (R[:, 0] > R[:, 1]))
print("test pairs ordered as the true return orders them by the control cost alone %.3f, by "
      "the %s alone %.3f" % (agree(C), FEAT, agree(D)))
dyn = DynamicParams.from_config(cfg, method="baseline", queries=min(NL, cfg.pref.max_queries))
F = len(env.feature_names)
buf = QueryBuffer.create(Segments(**{k: jnp.asarray(v) for k, v in train_p.items()}), jnp.asarray(train_l), jnp.ones(NL, bool),
                  Explanation(jnp.zeros((NL, F), bool), jnp.zeros((NL, F)), jnp.zeros((NL, F), bool)))
params = prog.init(jax.random.PRNGKey(1), dyn).reward_params
stats = labelled_obs_stats(buf, RunningStats.create((segs["obs"].shape[-1],)))
tx = optax.adam(3e-4); opt = tx.init(params)
@jax.jit
def sgd(params, opt, idx):
    b = jax.tree.map(lambda a: a[idx], buf)
    g = jax.grad(lambda p: prog.reward_loss(p, stats, b, dyn))(params)
    u, opt = tx.update(g, opt, params)
    return optax.apply_updates(params, u), opt
def evaluate(params):
    ts = Segments(**{k: jnp.asarray(v) for k, v in test_p.items()})
    pr = np.asarray(prog.segment_returns(params, stats, ts)).mean(0)
    acc = ((pr[:, 0] > pr[:, 1]) == (test_l > 0.5)).mean()
    prt = np.asarray(prog.segment_returns(params, stats, buf.pairs)).mean(0)
    train_acc = ((prt[:, 0] > prt[:, 1]) == (train_l > 0.5)).mean()
    # per-step correlation with true reward, distance and ctrl cost
    step_r = np.asarray(prog.rewards(params, stats, jnp.asarray(test_p["obs"][:200]), jnp.asarray(test_p["action"][:200]))[0]).ravel()
    tr_ = test_p["true_reward"][:200].ravel(); feat = SIGN * test_p["features"][:200, ..., 0].ravel(); ctrl = (test_p["action"][:200] ** 2).sum(-1).ravel()
    c = lambda a, b: np.corrcoef(a, b)[0, 1]
    return train_acc, acc, c(step_r, tr_), c(step_r, feat), c(step_r, -ctrl), step_r.std()
print("epoch 0 train_acc %.3f acc %.3f corr_true %.3f corr_feat %.3f corr_-ctrl %.3f std %.3f" % evaluate(params))
for ep in range(1, ARGS.epochs + 1):
    perm = rng.permutation(NL)
    for j in range(0, NL, 128):
        idx = perm[j:j+128]
        if len(idx) < 128: idx = np.concatenate([idx, perm[:128-len(idx)]])
        params, opt = sgd(params, opt, jnp.asarray(idx))
    if ep in (10, 50, 200, 1000, 2000, 5000) or ep == ARGS.epochs:
        print("epoch", ep, "train_acc %.3f acc %.3f corr_true %.3f corr_feat %.3f corr_-ctrl %.3f std %.3f" % evaluate(params))
