"""``llm-eval``: a backend's triples against labelled explanations, in the paper's Table 4 terms.

Input lines (JSONL): ``{"id", "task", "text", "labels": [{"feature", "sentiment", "value"}],
"context"?, "features"?}``. Metrics over all valid lines:

* feature accuracy: gold features the backend found / gold features;
* feature false positives: predicted features not in the gold set / predicted features;
* sentiment and magnitude accuracy: on the features both name, share with the same sentiment /
  value;
* exact-triple recall: gold triples reproduced exactly / gold triples.
"""

from __future__ import annotations

import json
from typing import Any, Iterable

from predilect_jax.language.backends import Backend
from predilect_jax.language.parse import SENTIMENTS, VALUES, Triple
from predilect_jax.language.registry import TaskLanguage, task_language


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
    try:
        task = task_language(obj["task"])
        task = task.with_features(obj.get("features"), obj.get("context"))
    except KeyError as e:
        raise LineError(str(e.args[0]) if e.args else str(e)) from None
    for i, lab in enumerate(obj.get("labels", [])):
        if lab["feature"] not in task.names:
            raise LineError(f"labels[{i}].feature = {lab['feature']!r}: not a feature of "
                            f"{task.task} ({', '.join(task.names)})")
    return task


class Scores:
    def __init__(self):
        self.gold = self.found = self.pred = self.false_pos = 0
        self.agree = self.sent_ok = self.value_ok = 0
        self.gold_triples = self.exact = 0
        self.lines = 0

    def add(self, gold: list[Triple], pred: list[Triple]) -> None:
        self.lines += 1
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

    def table(self) -> dict[str, Any]:
        r = lambda a, b: a / b if b else None  # noqa: E731
        return {
            "lines": self.lines,
            "feature_accuracy": r(self.found, self.gold),
            "feature_false_positive_rate": r(self.false_pos, self.pred),
            "sentiment_accuracy": r(self.sent_ok, self.agree),
            "magnitude_accuracy": r(self.value_ok, self.agree),
            "exact_triple_recall": r(self.exact, self.gold_triples),
            "counts": {"gold_features": self.gold, "predicted_features": self.pred,
                       "found": self.found, "false_positives": self.false_pos,
                       "agreed_features": self.agree},
        }


def evaluate(lines: Iterable[str], backend: Backend) -> tuple[dict, list[dict], list[dict]]:
    """(scores, predictions, errors): errors name the 1-based line and the reason."""
    scores, preds, errors = Scores(), [], []
    for n, raw in enumerate(lines, start=1):
        if not raw.strip():
            continue
        try:
            obj = read_line(raw)
            task = line_task(obj)
        except LineError as e:
            errors.append({"line": n, "reason": str(e)})
            continue
        triples, diag = backend.explain(obj["text"], task)
        gold = [Triple(lab["feature"], lab["sentiment"], lab["value"]) for lab in obj["labels"]]
        scores.add(gold, triples)
        preds.append({"id": obj["id"], "triples": [t.as_dict() for t in triples],
                      "diagnostics": diag})
    return scores.table(), preds, errors
