"""What the runs learned, read after training: evaluation of runs vmapped over runs and episodes
(``evaluate``); one episode drawn with the run's name and rewards, two side by side (``video``);
the effective query multiplier and its paired bootstrap interval, a sweep folder's multipliers
(``multiplier``); figures (``plots``); the offline reward-learning bench: segment pools of
graded policies, reward models trained on them by ``train_reward``, held-out scores
(``reward_bench``), and its host side: pool cache, batches by budget, summary, plots
(``reward_bench_run``).

May import: ``MAY_IMPORT``: the runs, the compiled core, the settings, the envs, and the
feedback package for its frames (``feedback.render``).
"""

MAY_IMPORT = ("config", "envs", "core", "runs", "feedback")
