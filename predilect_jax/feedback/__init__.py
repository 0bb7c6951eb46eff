"""Human feedback: query pairs rendered to videos, a labelling web app, durable answers, and
training from them (the paper's user study, section 5.3).

``queries``: sample segment pairs from a policy and render them; ``store``: the SQLite answer
store; ``server``: the labelling app; ``study``: answers to preferences, training and reports.
"""
