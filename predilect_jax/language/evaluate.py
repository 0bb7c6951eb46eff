"""``llm-eval``: a backend's triples against labelled explanations, in the paper's Table 4 terms.

Input lines (JSONL): ``{"id", "task", "text", "labels": [{"feature", "sentiment", "value"}],
"context"?, "features"?}`` (``features``: the task's features under the set's own names, any
``TaskLanguage.resolve`` accepts; labels use the same names). Every non-blank line is an item
and every item counts: one that cannot be scored (not JSON, bad labels, unknown task, names
that fit no feature) found nothing. Metrics over all items:

* feature accuracy: gold features the backend found / gold features;
* feature false positives: predicted features not in the gold set / predicted features;
* sentiment and magnitude accuracy: on the features both name, share with the same sentiment /
  value;
* exact-triple recall: gold triples reproduced exactly / gold triples;
* exact-item accuracy: items whose triples are exactly the gold ones / items.
"""

from __future__ import annotations

import json
import re
from typing import Any, Iterable

from predilect_jax.language.backends import Backend
from predilect_jax.language.limits import too_long
from predilect_jax.language.parse import SENTIMENTS, VALUES, Triple
from predilect_jax.language.registry import TaskLanguage
from predilect_jax.language.tasks import task_language


class LineError(ValueError):
    pass


def read_line(raw: str) -> dict[str, Any]:
    """Validates one JSONL line; raises ``LineError`` with the reason."""
    try:
        obj = json.loads(raw)
    except ValueError as e:
        raise LineError(f"not JSON ({e.msg} at column {e.colno})") from None
    except RecursionError:
        raise LineError("not JSON this parser can read (nested too deeply)") from None
    if not isinstance(obj, dict):
        raise LineError("not a JSON object")
    for key, kind in (("id", str), ("task", str), ("text", str)):
        if not isinstance(obj.get(key), kind):
            raise LineError(f"field {key!r} missing or not a string")
    if too_long(obj["text"]):
        raise LineError(f"field 'text': {too_long(obj['text'])}")
    labels = obj.get("labels", [])
    if not isinstance(labels, list):
        raise LineError("field 'labels' is not a list")
    for i, lab in enumerate(labels):
        if not isinstance(lab, dict) or not all(isinstance(lab.get(k), str)
                                                for k in ("feature", "sentiment", "value")):
            raise LineError(f"labels[{i}] needs string fields feature, sentiment, value")
        if lab["sentiment"] not in SENTIMENTS:
            raise LineError(f"labels[{i}].sentiment = {lab['sentiment']!r}: allowed: "
                            "positive, negative")
        if lab["value"] not in VALUES:
            raise LineError(f"labels[{i}].value = {lab['value']!r}: allowed: high, low")
    for key in ("features",):
        if key in obj and not (isinstance(obj[key], list)
                               and all(isinstance(x, str) for x in obj[key])):
            raise LineError("field 'features' is not a list of strings")
    if "context" in obj and not isinstance(obj["context"], str):
        raise LineError("field 'context' is not a string")
    return obj


def line_task(obj: dict[str, Any]) -> TaskLanguage:
    """The task of a checked line: its ``features`` (any names ``TaskLanguage.resolve``
    accepts) and ``context`` applied. Without ``features``, labels may still name features
    their own way: each such name stands in for the feature it resolves to."""
    try:
        task = task_language(obj["task"])
        names = obj.get("features")
        if not names:
            own = {}
            for lab in obj.get("labels", []):
                if lab["feature"] not in task.names:
                    own[task.resolve(lab["feature"]).name] = lab["feature"]
            names = [own.get(n, n) for n in task.names] if own else None
        task = task.with_features(names, obj.get("context"))
    except KeyError as e:
        raise LineError(str(e.args[0]) if e.args else str(e)) from None
    for i, lab in enumerate(obj.get("labels", [])):
        if lab["feature"] not in task.names:
            raise LineError(f"labels[{i}].feature = {lab['feature']!r}: not one of the line's "
                            f"features ({', '.join(task.names)})")
    return task


class Scores:
    """Counts over items (explanations): gold and predicted features, agreement, exact
    triples. An item that could not be scored (``skip``) counts as found nothing: its gold
    features, where its labels could be read, are misses."""

    def __init__(self):
        self.gold = self.found = self.pred = self.false_pos = 0
        self.agree = self.sent_ok = self.value_ok = 0
        self.gold_triples = self.exact = 0
        self.lines = 0  # items scored
        self.items = self.items_exact = self.skipped = 0

    def add(self, gold: list[Triple], pred: list[Triple]) -> None:
        self.lines += 1
        self.items += 1
        g = {t.feature: t for t in gold}
        p = {t.feature: t for t in pred}
        self.gold += len(g)
        self.pred += len(p)
        self.found += len(g.keys() & p.keys())
        self.false_pos += len(p.keys() - g.keys())
        for f in g.keys() & p.keys():
            self.agree += 1
            self.sent_ok += g[f].sentiment == p[f].sentiment
            self.value_ok += g[f].value == p[f].value
        self.gold_triples += len(g)
        self.exact += sum(1 for f, t in g.items() if p.get(f) == t)
        self.items_exact += g == p

    def skip(self, gold: list[Triple] | None) -> None:
        """An item that was not scored; ``gold``: its labels, or None if unreadable."""
        self.items += 1
        self.skipped += 1
        if gold:
            n = len({t.feature for t in gold})
            self.gold += n
            self.gold_triples += n

    def table(self) -> dict[str, Any]:
        r = lambda a, b: a / b if b else None  # noqa: E731
        return {
            "items": self.items,
            "lines": self.lines,
            "skipped": self.skipped,
            "feature_accuracy": r(self.found, self.gold),
            "feature_false_positive_rate": r(self.false_pos, self.pred),
            "sentiment_accuracy": r(self.sent_ok, self.agree),
            "magnitude_accuracy": r(self.value_ok, self.agree),
            "exact_triple_recall": r(self.exact, self.gold_triples),
            "exact_item_accuracy": r(self.items_exact, self.items),
            "counts": {"gold_features": self.gold, "predicted_features": self.pred,
                       "found": self.found, "false_positives": self.false_pos,
                       "agreed_features": self.agree},
        }


def _gold(obj: dict[str, Any]) -> list[Triple]:
    return [Triple(lab["feature"], lab["sentiment"], lab["value"]) for lab in obj["labels"]]


def reason_kind(reason: str) -> str:
    """A skip reason with its quoted values and numbers elided, to count alike reasons."""
    return re.sub(r"\d+", "N", re.sub(r"'[^']*'", "'...'", reason))


def evaluate(lines: Iterable[str], backend: Backend) -> tuple[dict, list[dict], list[dict]]:
    """(scores, predictions, errors) over every non-blank line, each one item.

    Scores are over all items: a skipped item (a line that is not JSON, has bad labels, an
    unknown task or feature names that fit no feature) counts as found nothing. ``scores``
    also has ``per_task`` (the same table per task), ``skip_reasons`` (``{kind: count}``) and
    ``backend_errors`` (items whose backend call failed; scored, as found nothing). ``errors``
    name the 1-based line and the reason.
    """
    total, per_task, preds, errors = Scores(), {}, [], []
    backend_errors = 0
    for n, raw in enumerate(lines, start=1):
        if not raw.strip():
            continue
        obj = None
        try:
            obj = read_line(raw)
            task = line_task(obj)
        except LineError as e:
            errors.append({"line": n, "reason": str(e)})
            gold = _gold(obj) if obj is not None else None
            total.skip(gold)
            if obj is not None:
                per_task.setdefault(obj["task"], Scores()).skip(gold)
            continue
        triples, diag = backend.explain(obj["text"], task)
        backend_errors += "error" in diag
        gold = _gold(obj)
        total.add(gold, triples)
        per_task.setdefault(obj["task"], Scores()).add(gold, triples)
        preds.append({"id": obj["id"], "task": obj["task"],
                      "triples": [t.as_dict() for t in triples], "diagnostics": diag})
    table = total.table()
    kinds: dict[str, int] = {}
    for e in errors:
        kinds[reason_kind(e["reason"])] = kinds.get(reason_kind(e["reason"]), 0) + 1
    table.update(per_task={t: per_task[t].table() for t in sorted(per_task)},
                 skip_reasons=dict(sorted(kinds.items(), key=lambda kv: -kv[1])),
                 backend_errors=backend_errors)
    return table, preds, errors
