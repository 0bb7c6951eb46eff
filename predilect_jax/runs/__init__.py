"""Runs on the host, around the compiled program: a sweep's runs (``RunSpec``), its ``--grid``
axes and their dynamic values (``grid``); verified orbax checkpoints (``checkpoint``); JSON,
provenance and run folders (``results``); reading a sweep folder back: metadata, metrics,
statistics, summaries, merge (``summary``); a run's metrics files, ``metrics.csv``,
``metrics.jsonl`` and TensorBoard events, truncated on resume (``metrics_log``); faults at the
host edge, a first SIGTERM or SIGINT turned into a stop after the chunk with a checkpoint and a
full disk recognised however the writer raised it (``faults``); the one host loop: batches,
sharding, chunks, checkpoints, resume (``sweep``); what a run learned, outside training:
``load(folder, run)`` (a ``Run``: policy, reward, rollout, from the newest intact checkpoint of a
sweep folder or from an export folder) and ``export`` (``run``).

May import: ``MAY_IMPORT``: the compiled core, the settings and the envs.
"""

MAY_IMPORT = ("config", "envs", "core")
