"""The offline rules' reading of one text as a set of (feature, sentiment, value), shared by the
language rule tests."""

from predilect_jax.language.offline import explain_offline
from predilect_jax.language.tasks import task_language


def read(text: str, task: str) -> set[tuple[str, str, str]]:
    triples, _ = explain_offline(text, task_language(task))
    return {(t.feature, t.sentiment, t.value) for t in triples}
