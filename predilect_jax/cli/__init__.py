"""The ``predilect`` command line: the option types, output-path and ``--env`` checks and
``UsageError``, the one-line error of bad command-line input (``argtypes``); a run's options,
each declared with its config path (``TrainConfig.from_settings`` applies them), and the
generated ``--ppo.*`` / ``--pref.*`` flags (``run_options``); every command's options
(``build_parser``, ``parser``); the training commands: train, sweep, reward-bench, plot,
merge, feedback (``commands``); compare (``compare``); evaluate and export
(``run_commands``); explain, llm-eval and ``--vocab`` files (``language_commands``); the labelling study's commands
(``feedback_commands``); the progress bar and live table (``display``); the entry point: parse,
dispatch, every error as one line (``main``; ``python -m predilect_jax.cli`` is ``__main__``).

May import: ``MAY_IMPORT``: every package below it (the commands import theirs on demand).
Nothing of the project imports the command line but the Python API (``predilect_jax.api``, which
runs its parser and commands), and nothing at all imports its entry point ``main``.
"""

MAY_IMPORT = ("config", "envs", "language", "core", "runs", "feedback", "analysis")
