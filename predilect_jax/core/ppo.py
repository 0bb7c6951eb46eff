"""PPO in pure JAX: Gaussian policy (distrax), GAE, clipped objective, normalisation.

The reward PPO optimises is a function passed in, ``reward_fn(reward_params, obs, action,
next_obs, true_reward) -> [B]``, and ``reward_params`` is an argument of the compiled update,
so a learned reward model can change between updates without recompiling.

Static configuration (shapes, loop counts, network sizes) lives in ``config.PPOConfig``; values one may
sweep (learning rate, discount, GAE lambda, clip range, loss weights) in ``PPOParams``, a pytree of
arrays that can be vmapped over runs.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable, Sequence

import distrax
import flax.linen as nn
import jax
import jax.numpy as jnp
import optax
from flax import struct

from predilect_jax.config import ACTIVATION_NAMES, PPOConfig
from predilect_jax.core.normalize import RunningStats

RewardFn = Callable[[Any, jax.Array, jax.Array, jax.Array, jax.Array], jax.Array]

ACTIVATIONS = {"relu": nn.relu, "tanh": nn.tanh, "elu": nn.elu, "swish": nn.swish}
assert tuple(ACTIVATIONS) == ACTIVATION_NAMES


@struct.dataclass
class PPOParams:
    """Dynamic PPO values (scalars, or ``[R]`` when vmapped over R runs)."""

    learning_rate: jax.Array
    gamma: jax.Array
    gae_lambda: jax.Array
    clip_eps: jax.Array
    ent_coef: jax.Array
    vf_coef: jax.Array

    @classmethod
    def from_config(cls, cfg: PPOConfig) -> PPOParams:
        f = lambda v: jnp.asarray(v, jnp.float32)  # noqa: E731
        return cls(f(cfg.learning_rate), f(cfg.gamma), f(cfg.gae_lambda), f(cfg.clip_eps),
                   f(cfg.ent_coef), f(cfg.vf_coef))


class MLP(nn.Module):
    hidden: Sequence[int]
    out: int
    activation: str
    out_scale: float = 1.0  # multiplies the output layer's initial weights

    @nn.compact
    def __call__(self, x):
        act = ACTIVATIONS[self.activation]
        for h in self.hidden:
            x = act(nn.Dense(h)(x))
        lecun = nn.initializers.lecun_normal()
        return nn.Dense(self.out, kernel_init=lambda *a: self.out_scale * lecun(*a))(x)


class ActorCritic(nn.Module):
    """Separate actor and critic MLPs; a state-independent log std."""

    action_size: int
    cfg: PPOConfig

    def setup(self):
        c = self.cfg
        self.actor = MLP(tuple(c.actor_hidden), self.action_size, c.activation,
                         c.actor_out_scale)
        self.critic = MLP(tuple(c.critic_hidden), 1, c.activation)
        self.log_std = self.param(
            "log_std", nn.initializers.constant(c.log_std_init), (self.action_size,)
        )

    def __call__(self, obs):
        mean = self.actor(obs)
        if self.cfg.actor_output == "tanh":
            mean = jnp.tanh(mean)
        return mean, self.log_std, self.critic(obs)[..., 0]

    def value(self, obs):
        return self.critic(obs)[..., 0]


def policy_dist(mean: jax.Array, log_std: jax.Array) -> distrax.Distribution:
    return distrax.MultivariateNormalDiag(mean, jnp.exp(jnp.broadcast_to(log_std, mean.shape)))


@struct.dataclass
class Transition:
    """One rollout step for a batch of envs; every field has leading axes ``[T, B]`` when stacked.

    ``next_obs`` is the observation the step reached before any automatic reset.
    """

    obs: jax.Array
    action: jax.Array
    log_prob: jax.Array
    reward: jax.Array
    true_reward: jax.Array
    termination: jax.Array
    truncation: jax.Array
    next_obs: jax.Array
    features: jax.Array
    episode_return: jax.Array
    episode_done: jax.Array
    restart: jax.Array  # 1.0 where obs is the first observation of a new episode
    logged: dict  # the env's ``logged_info`` entries per step (e.g. social_nav's gain)


@struct.dataclass
class PPOState:
    params: Any
    opt_state: Any
    obs_stats: RunningStats
    return_stats: RunningStats
    discounted_return: jax.Array  # [B] running discounted return for reward scaling
    env_state: Any
    rng: jax.Array
    env_steps: jax.Array
    updates: jax.Array


def compute_gae(
    rewards: jax.Array,
    values: jax.Array,
    next_values: jax.Array,
    termination: jax.Array,
    truncation: jax.Array,
    gamma: jax.Array,
    gae_lambda: jax.Array,
) -> tuple[jax.Array, jax.Array]:
    """Generalised advantage estimates with termination and truncation kept apart.

    delta_t = r_t + gamma * (1 - term_t) * V(s'_t) - V(s_t), where s'_t is the state the step
    reached (before any reset); A_t = delta_t + gamma * lambda * (1 - done_t) * A_{t+1} with
    done_t = term_t or trunc_t. A truncated step thus bootstraps from V(s'_t) but does not
    carry the next episode's advantage back.

    Args:
      rewards, values, next_values, termination, truncation: ``[T, B]``.
      gamma, gae_lambda: scalars.

    Returns:
      advantages ``[T, B]`` and value targets ``advantages + values``.
    """
    deltas = rewards + gamma * (1.0 - termination) * next_values - values
    not_done = 1.0 - jnp.maximum(termination, truncation)

    def body(carry, x):
        delta, nd = x
        adv = delta + gamma * gae_lambda * nd * carry
        return adv, adv

    _, adv = jax.lax.scan(body, jnp.zeros_like(deltas[0]), (deltas, not_done), reverse=True)
    return adv, adv + values


def ppo_loss(params, apply, batch: Transition, obs_n, advantages, targets, hp):
    """Clipped PPO objective on a minibatch (leading axis ``[M]``); advantages are normalised
    per minibatch. Returns (loss, aux metrics)."""
    mean, log_std, value = apply(params, obs_n)
    dist = policy_dist(mean, log_std)
    log_prob = dist.log_prob(batch.action)
    ratio = jnp.exp(log_prob - batch.log_prob)
    adv = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
    pg = -jnp.minimum(ratio * adv, jnp.clip(ratio, 1 - hp.clip_eps, 1 + hp.clip_eps) * adv).mean()
    v_loss = jnp.mean((targets - value) ** 2)
    entropy = dist.entropy().mean()
    loss = pg + hp.vf_coef * v_loss - hp.ent_coef * entropy
    approx_kl = jnp.mean((ratio - 1) - jnp.log(ratio))
    clip_frac = jnp.mean(jnp.abs(ratio - 1) > hp.clip_eps)
    return loss, dict(policy_loss=pg, value_loss=v_loss, entropy=entropy, approx_kl=approx_kl,
                      clip_fraction=clip_frac)


def true_reward_fn(reward_params, obs, action, next_obs, true_reward):
    """The environment's own reward (PPO on the true reward)."""
    del reward_params, obs, action, next_obs
    return true_reward


@dataclasses.dataclass(frozen=True)
class PPO:
    """PPO bound to a batched env (``envs.wrappers.wrap``) and a reward function.

    ``init(rng, hp)`` builds a ``PPOState``; ``update(state, hp, reward_params)`` runs one rollout
    of ``unroll_length`` steps and ``update_epochs`` passes of minibatch SGD, returning the new
    state, scalar metrics and the rollout (``Transition`` with axes ``[T, B]``).
    """

    env: Any
    cfg: PPOConfig
    reward_fn: RewardFn = true_reward_fn
    # bonus_fn(reward_params, obs [T, B, O]) -> [T, B], added to the rollout's rewards before
    # PPO's reward scaling (an exploration bonus over the whole batch); None: none
    bonus_fn: Callable[[Any, jax.Array], jax.Array] | None = None

    @property
    def network(self) -> ActorCritic:
        return ActorCritic(self.env.action_size, self.cfg)

    def optimizer(self, learning_rate) -> optax.GradientTransformation:
        return optax.chain(
            optax.clip_by_global_norm(self.cfg.max_grad_norm),
            optax.inject_hyperparams(optax.adam)(learning_rate=learning_rate, eps=1e-5),
        )

    def init(self, rng: jax.Array, hp: PPOParams) -> PPOState:
        k_net, k_env, k_run = jax.random.split(rng, 3)
        obs_size = self.env.observation_size
        params = self.network.init(k_net, jnp.zeros((1, obs_size)))
        opt_state = self.optimizer(hp.learning_rate).init(params)
        env_state = self.env.reset(jax.random.split(k_env, self.cfg.num_envs))
        return PPOState(
            params=params,
            opt_state=opt_state,
            obs_stats=RunningStats.create((obs_size,)),
            return_stats=RunningStats.create(),
            discounted_return=jnp.zeros(self.cfg.num_envs),
            env_state=env_state,
            rng=k_run,
            env_steps=jnp.zeros((), jnp.int32),
            updates=jnp.zeros((), jnp.int32),
        )

    def _norm_obs(self, stats: RunningStats, obs):
        return stats.normalize(obs) if self.cfg.normalize_obs else obs

    def policy(self, state: PPOState, obs: jax.Array) -> distrax.Distribution:
        """The current policy's action distribution for raw observations ``[..., O]``."""
        mean, log_std, _ = self.network.apply(state.params, self._norm_obs(state.obs_stats, obs))
        return policy_dist(mean, log_std)

    def rollout(self, state: PPOState, reward_params) -> tuple[PPOState, Transition]:
        def step(carry, _):
            env_state, rng = carry
            rng, k = jax.random.split(rng)
            obs = env_state.obs
            dist = self.policy(state, obs)
            action = dist.sample(seed=k)
            log_prob = dist.log_prob(action)
            nstate = self.env.step(env_state, jnp.clip(action, -1.0, 1.0))
            info = nstate.info
            next_obs = info["last_obs"]
            true_r = info["true_reward"]
            reward = self.reward_fn(reward_params, obs, action, next_obs, true_r)
            tr = Transition(
                obs=obs, action=action, log_prob=log_prob, reward=reward, true_reward=true_r,
                termination=info["termination"], truncation=info["truncation"],
                next_obs=next_obs, features=info["features"],
                episode_return=info["episode_return"], episode_done=nstate.done,
                restart=env_state.done,
                logged={k: info[k] for k in getattr(self.env, "logged_info", ())},
            )
            return (nstate, rng), tr

        (env_state, rng), traj = jax.lax.scan(
            step, (state.env_state, state.rng), None, length=self.cfg.unroll_length
        )
        return state.replace(env_state=env_state, rng=rng), traj

    def evaluate(self, state: PPOState, rng: jax.Array, num_envs: int, steps: int) -> jax.Array:
        """True return ``[num_envs]`` of one episode in each of ``num_envs`` fresh envs, actions
        sampled from the current policy (stochastic, as brax's evaluator does by default), each
        episode cut at ``steps`` steps. Steps after an env's first episode ends do not count.
        The key of step t is ``fold_in(rng, t)``: a longer evaluation repeats a shorter one."""
        k_reset, k_run = jax.random.split(rng)
        env_state = self.env.reset(jax.random.split(k_reset, num_envs))

        def step(carry, t):
            es, ret, alive = carry
            action = self.policy(state, es.obs).sample(seed=jax.random.fold_in(k_run, t))
            ns = self.env.step(es, jnp.clip(action, -1.0, 1.0))
            ret = ret + alive * ns.info["true_reward"]
            return (ns, ret, alive * (1.0 - ns.done)), None

        init = (env_state, jnp.zeros(num_envs), jnp.ones(num_envs))
        (_, ret, _), _ = jax.lax.scan(step, init, jnp.arange(steps))
        return ret

    def update(self, state: PPOState, hp: PPOParams, reward_params=None):
        cfg = self.cfg
        apply = self.network.apply
        state, traj = self.rollout(state, reward_params)

        # Reward scaling by the running std of the discounted return (SB3 VecNormalize).
        rewards = traj.reward
        if self.bonus_fn is not None:
            rewards = rewards + self.bonus_fn(reward_params, traj.obs)
        ret_stats, disc = state.return_stats, state.discounted_return
        if cfg.normalize_reward:
            def ret_step(d, x):
                r, done = x
                d = d * hp.gamma + r
                return d * (1.0 - done), d

            disc, rets = jax.lax.scan(ret_step, disc, (rewards, traj.episode_done))
            ret_stats = ret_stats.update(rets)
            rewards = jnp.clip(rewards / jnp.sqrt(ret_stats.var + 1e-8), -10.0, 10.0)

        obs_n = self._norm_obs(state.obs_stats, traj.obs)
        next_n = self._norm_obs(state.obs_stats, traj.next_obs)
        values = apply(state.params, obs_n, method=ActorCritic.value)
        next_values = apply(state.params, next_n, method=ActorCritic.value)
        adv, targets = compute_gae(rewards, values, next_values, traj.termination,
                                   traj.truncation, hp.gamma, hp.gae_lambda)

        n = cfg.batch_size
        flat = lambda x: x.reshape((n,) + x.shape[2:])  # noqa: E731
        data = (jax.tree.map(flat, traj), flat(obs_n), flat(adv), flat(targets))
        tx = self.optimizer(hp.learning_rate)
        grad_fn = jax.value_and_grad(ppo_loss, has_aux=True)

        def sgd_step(carry, mb):
            params, opt_state = carry
            batch, o, a, t = mb
            (_, aux), grads = grad_fn(params, apply, batch, o, a, t, hp)
            updates, opt_state = tx.update(grads, opt_state, params)
            return (optax.apply_updates(params, updates), opt_state), aux

        def epoch(carry, k):
            perm = jax.random.permutation(k, n)
            shuffled = jax.tree.map(
                lambda x: x[perm].reshape((cfg.num_minibatches, cfg.minibatch_size) + x.shape[1:]),
                data,
            )
            return jax.lax.scan(sgd_step, carry, shuffled,
                                unroll=min(cfg.sgd_unroll, cfg.num_minibatches))

        rng, k = jax.random.split(state.rng)
        (params, opt_state), aux = jax.lax.scan(
            epoch, (state.params, state.opt_state), jax.random.split(k, cfg.update_epochs)
        )
        obs_stats = state.obs_stats.update(traj.obs) if cfg.normalize_obs else state.obs_stats

        done = traj.episode_done
        n_done = done.sum()
        metrics = {k: v.mean() for k, v in aux.items()}
        metrics.update(
            episodes=n_done,
            episode_return=jnp.where(
                n_done > 0, (traj.episode_return * done).sum() / jnp.maximum(n_done, 1), jnp.nan
            ),
            reward_mean=traj.reward.mean(),
            true_reward_mean=traj.true_reward.mean(),
        )
        new_state = state.replace(
            params=params, opt_state=opt_state, obs_stats=obs_stats, return_stats=ret_stats,
            discounted_return=disc, rng=rng, env_steps=state.env_steps + n,
            updates=state.updates + 1,
        )
        metrics["env_steps"] = new_state.env_steps
        return new_state, metrics, traj

    def act(self, state: PPOState, obs: jax.Array) -> jax.Array:
        """Deterministic action (the policy mean) for ``obs`` ``[..., O]``."""
        return jnp.clip(self.policy(state, obs).mean(), -1.0, 1.0)
