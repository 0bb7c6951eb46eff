"""The compiled core: one training run as one jitted program. Running statistics (``normalize``);
the segment ring buffer (``segments``); highlight windows and losses (``highlights``); the
simulated teacher and explainer (``teacher``); Bradley-Terry CE and eq. 7 (``losses``); the
reward MLP ensemble (``reward_model``); networks, GAE, the clipped loss and the PPO update
(``ppo``); the run's pytrees (``DynamicParams``, ``QueryBuffer``, ``TrainState``) and pure
functions on them (``state``); ``train_reward``, epochs of reward-model steps over the labelled
queries, each on the smallest row bucket that holds them (``reward_training``);
``make_train(config)``, the compiled program with ``init``, ``step_chunk`` and ``train``
(``train``); envs of one's own checked by one traced reset and step, ``register_env`` and
``check_env`` (``external_envs``).

May import: ``MAY_IMPORT``: the settings and the envs; nothing that runs on the host around a
program (runs, analysis, the command line).
"""

MAY_IMPORT = ("config", "envs")
