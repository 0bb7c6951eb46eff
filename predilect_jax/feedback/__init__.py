"""Human feedback: query pairs rendered to videos, a labelling web app, durable answers, and
training from them (the paper's user study, section 5.3).

``queries``: sample segment pairs from a policy and render them; ``store``: the SQLite answer
store; ``server``: the labelling app and ``guard`` its guard, ``pages`` its pages; ``render``:
the frames of an episode; ``study``: answers to preferences, training and reports. Its commands
are the command line's (``cli.feedback_commands``).

May import: ``MAY_IMPORT``: the runs, the compiled core, the language layer, the settings and
the envs.
"""

MAY_IMPORT = ("config", "envs", "language", "core", "runs")
