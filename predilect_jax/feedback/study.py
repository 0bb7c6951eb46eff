"""From a study's answers to training, CSV and a report.

Answers join back to the exact stored segments by query id. ``A`` prefers the first segment
(label 1), ``B`` the second (label 0), ``none`` is a tie (0.5) or dropped (``none="drop"``).
Texts go through a language backend (cached next to the answer database, so a retrain replays
the same triples) and become the explanation arrays the training program uses; answers without
text, and ties, carry no explanation. Training follows the paper's social-navigation protocol:
the reward model is trained once on the whole batch (one feedback session, no teacher queries),
then PPO trains on it; the result is a sweep folder (one run per seed) that ``predilect plot``
reads.
"""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path
from typing import Any

import jax.numpy as jnp
import numpy as np

from predilect_jax.runs import results
from predilect_jax.feedback import queries as queries_lib
from predilect_jax.feedback.store import ATTENTION_ID, read_rows
from predilect_jax.core.highlights import Explanation
from predilect_jax.language.parse import Triple
from predilect_jax.config import ConfigError
from predilect_jax.core.train import QueryBuffer, TrainConfig, TrainProgram, make_train

NONE_MODES = ("tie", "drop")
FEEDBACK_METHODS = ("predilect", "baseline", "llm-only")


def finished(rows: list[dict]) -> list[dict]:
    """The study's answers: finished rows, attention checks left out."""
    return [r for r in rows if r["done"] and r["query_id"] != ATTENTION_ID]


def explanation_arrays(triples: list[Triple], feature_names: list[str], task
                       ) -> dict[str, np.ndarray]:
    """Triples (features by their language name, e.g. "distance to human") -> present /
    sentiment / high ``[F]`` over the env's ``feature_names``; unknown features are refused."""
    f = len(feature_names)
    out = {"present": np.zeros(f, bool), "sentiment": np.zeros(f, np.float32),
           "high": np.zeros(f, bool)}
    env_name = {lf.name: lf.feature for lf in task.features}
    for t in triples:
        column = env_name.get(t.feature)
        if column not in feature_names:
            raise ConfigError(f"triple feature {t.feature!r} is not a feature of task "
                              f"{task.task!r}; allowed: {', '.join(env_name)}")
        i = feature_names.index(column)
        out["present"][i] = True
        out["sentiment"][i] = 1.0 if t.sentiment == "positive" else -1.0
        out["high"][i] = t.value == "high"
    return out


def build_queries(query_dir: str | Path, rows: list[dict], backend, none: str = "tie"
                  ) -> tuple[QueryBuffer, list[dict]]:
    """(query buffer ``[M]`` of the answers, one record per answer with its triples)."""
    from predilect_jax.language.tasks import task_language

    if none not in NONE_MODES:
        raise ConfigError(f"none = {none!r}: allowed: {', '.join(NONE_MODES)}")
    meta, arrays = queries_lib.load(query_dir)
    index = {p["id"]: i for i, p in enumerate(meta["pairs"])}
    task = task_language(meta["env"])
    names = list(meta["feature_names"])
    picked, labels, expl, records = [], [], [], []
    for r in finished(rows):
        if r["query_id"] not in index:
            raise ConfigError(f"answer of {r['participant']!r} names query {r['query_id']!r}, "
                              f"which {query_dir}/queries.json does not have (wrong folder?)")
        if r["choice"] == "none" and none == "drop":
            records.append({**r, "label": None, "triples": [], "used": False})
            continue
        label = {"A": 1.0, "B": 0.0, "none": 0.5}[r["choice"]]
        triples: list[Triple] = []
        diag: dict[str, Any] = {}
        if r["choice"] != "none" and r["text"]:
            triples, diag = backend.explain(r["text"], task)
        e = explanation_arrays(triples, names, task)
        picked.append(index[r["query_id"]])
        labels.append(label)
        expl.append(e)
        records.append({**r, "label": label, "triples": [t.as_dict() for t in triples],
                        "language": diag, "used": True})
    if not picked:
        raise ConfigError("no usable answers (every answer is unfinished, an attention check, "
                          "or a dropped 'none')")
    idx = np.asarray(picked)
    buf = QueryBuffer.create(
        pairs=queries_lib.to_segments(arrays, idx), label=jnp.asarray(labels, jnp.float32),
        valid=jnp.ones(len(idx), bool),
        explanation=Explanation(*(jnp.asarray(np.stack([e[k] for e in expl]))
                                  for k in ("present", "sentiment", "high"))))
    return buf, records


@dataclasses.dataclass(frozen=True)
class FixedQueriesProgram(TrainProgram):
    """The training program with its query buffer filled from a study before training."""

    fixed: Any = None  # QueryBuffer [M]

    def init(self, rng, dyn):
        state = super().init(rng, dyn)
        return state.replace(queries=self.fixed, queries_used=dyn.budget)


def feedback_config(env: str, preset: str, num_queries: int, segment_length: int,
                    method: str = "predilect", steps: int | None = None) -> TrainConfig:
    base = TrainConfig.from_preset(env, preset, method=method)
    pref = dataclasses.replace(base.pref, max_queries=num_queries, num_sessions=1,
                               segment_length=segment_length,
                               segment_capacity=max(base.pref.segment_capacity, 2))
    cfg = dataclasses.replace(base, pref=pref, queries=num_queries,
                              total_steps=steps or base.total_steps)
    cfg.validate()
    return cfg


def train(query_dir: str | Path, answers: str | Path, out: str | Path, method: str = "predilect",
          preset: str = "paper", steps: int | None = None, seeds: int = 1, none: str = "tie",
          backend_name: str = "offline", cache: str | Path | None = None,
          name: str | None = None, progress=None) -> dict[str, Any]:
    """Trains from a study's answers; returns the sweep's result (folder, summary, timing)."""
    from predilect_jax.language.backends import make_backend
    from predilect_jax.runs.grid import RunSpec
    from predilect_jax.runs.sweep import Sweep

    if method not in FEEDBACK_METHODS:
        raise ConfigError(f"method {method!r}: allowed: {', '.join(FEEDBACK_METHODS)}")
    if seeds < 1:
        raise ConfigError(f"seeds = {seeds!r}: must be a positive integer")
    answers = Path(answers)
    rows = read_rows(answers)
    cache = Path(cache) if cache else answers.with_name(answers.stem + "-language-cache")
    backend = make_backend(backend_name, cache)
    meta_q, _ = queries_lib.load(query_dir)
    buf, records = build_queries(query_dir, rows, backend, none)
    m = int(buf.label.shape[0])
    cfg = feedback_config(meta_q["env"], preset, m, meta_q["segment_length"], method, steps)
    prog = make_train(cfg)
    prog = FixedQueriesProgram(**{f.name: getattr(prog, f.name)
                                  for f in dataclasses.fields(TrainProgram)}, fixed=buf)
    specs = [RunSpec(method, m, s) for s in range(seeds)]
    folder = results.new_run_dir(out, name or f"{meta_q['env']}-feedback")
    meta = {"kind": "feedback", "env": meta_q["env"],
            "train": results.json_form(cfg),
            "grid": [dataclasses.asdict(s) for s in specs],
            "steps_per_run": cfg.num_chunks * cfg.steps_per_chunk,
            "feedback": {"queries": str(query_dir), "answers": str(answers), "none": none,
                         "backend": backend_name, "language_cache": str(cache),
                         "answers_used": m, "participants": len({r["participant"] for r in
                                                                 finished(rows)})},
            "environment": results.environment_info()}
    results.write_json(folder / "sweep.json", meta)
    with open(folder / "answers.jsonl", "w") as f:
        for r in records:
            f.write(json.dumps(r) + "\n")
    sweep = Sweep(cfg, specs, folder, meta, checkpoint_every=10**9, progress=progress, prog=prog)
    return {**sweep.run(), "folder": folder}


def pair_accuracy(run_folder: str | Path, run: str, query_dir: str | Path,
                  tie: float = 0.0) -> dict[str, float]:
    """How often a trained run's reward model orders held-out pairs like their true returns.

    ``query_dir``: pairs the study did not use (e.g. ``feedback queries`` with another seed).
    Pairs whose true returns differ by ``tie`` or less are left out. Returns accuracy, the
    number of pairs scored and the correlation of predicted and true segment returns.
    """
    from predilect_jax.runs.sweep import load_run_state

    prog, state = load_run_state(run_folder, run)
    _, arrays = queries_lib.load(query_dir)
    segs = queries_lib.to_segments(arrays)
    pred = np.asarray(prog.state_segment_returns(state, segs)).mean(0)  # [N, 2]
    true = arrays["true_reward"].sum(-1)  # [N, 2]
    keep = np.abs(true[:, 0] - true[:, 1]) > tie
    agree = (pred[:, 0] > pred[:, 1]) == (true[:, 0] > true[:, 1])
    return {"accuracy": float(agree[keep].mean()) if keep.any() else float("nan"),
            "pairs": int(keep.sum()),
            "return_correlation": float(np.corrcoef(pred.ravel(), true.ravel())[0, 1])}


# --- export and report ------------------------------------------------------------------------

FORMULA_START = ("=", "+", "-", "@", "\t", "\r")  # what a spreadsheet reads as a formula


def csv_cell(value):
    """``value`` for a CSV cell: a string a spreadsheet would run as a formula (starting with
    ``= + - @``, tab or carriage return) gets a leading single quote, so it shows as text."""
    if isinstance(value, str) and value.startswith(FORMULA_START):
        return "'" + value
    return value


def export_csv(answers: str | Path, out) -> int:
    """Writes every row of the answer database as CSV to ``out`` (a path or a text file);
    formula-like text cells are neutralised (``csv_cell``)."""
    rows = read_rows(answers)
    cols = ("participant", "query_id", "choice", "text", "done", "chosen_at", "done_at")
    own = isinstance(out, (str, Path))
    f = open(out, "w", newline="") if own else out
    try:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        w.writerows({k: csv_cell(v) for k, v in r.items()} for r in rows)
    finally:
        if own:
            f.close()
    return len(rows)


def read_labels(path: str | Path) -> dict[tuple[str, str], list[Triple]]:
    """A labeller's triples: CSV with columns participant, query_id, feature, sentiment, value
    (one row per triple; a row with an empty feature marks a text with no triple)."""
    out: dict[tuple[str, str], list[Triple]] = {}
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        need = {"participant", "query_id", "feature", "sentiment", "value"}
        if not reader.fieldnames or not need <= set(reader.fieldnames):
            raise ConfigError(f"{path}: needs columns {', '.join(sorted(need))}; has "
                              f"{', '.join(reader.fieldnames or [])}")
        for i, r in enumerate(reader, start=2):
            key = (r["participant"], r["query_id"])
            out.setdefault(key, [])
            if not r["feature"].strip():
                continue
            if r["sentiment"] not in ("positive", "negative") or r["value"] not in ("high", "low"):
                raise ConfigError(f"{path}:{i}: sentiment {r['sentiment']!r} / value "
                                  f"{r['value']!r}; allowed: positive|negative, high|low")
            out[key].append(Triple(r["feature"].strip(), r["sentiment"], r["value"]))
    return out


def report(answers: str | Path, query_dir: str | Path | None = None,
           labels: str | Path | None = None, backend=None) -> dict[str, Any]:
    """Counts like the paper's, the attention check, and (with ``labels``) the LLM metrics."""
    rows = read_rows(answers)
    done = finished(rows)
    chosen = [r for r in done if r["choice"] in ("A", "B")]
    checks = [r for r in rows if r["done"] and r["query_id"] == ATTENTION_ID]
    share = lambda a, b: a / b if b else None  # noqa: E731
    out: dict[str, Any] = {
        "participants": len({r["participant"] for r in rows}),
        "answers": len(done),
        "unfinished": sum(1 for r in rows if not r["done"]),
        "share_none": share(sum(r["choice"] == "none" for r in done), len(done)),
        "share_with_text": share(sum(bool(r["text"]) for r in chosen), len(chosen)),
        "mean_text_words": share(sum(len((r["text"] or "").split()) for r in chosen if r["text"]),
                                 sum(bool(r["text"]) for r in chosen)),
        "attention_checks": len(checks),
        "attention_passed": sum(r["choice"] == "none" for r in checks),
    }
    if labels is not None:
        from predilect_jax.language.evaluate import Scores
        from predilect_jax.language.tasks import task_language

        if query_dir is None or backend is None:
            raise ConfigError("labels need the query folder (its task) and a language backend")
        meta, _ = queries_lib.load(query_dir)
        task = task_language(meta["env"])
        gold = {k: [dataclasses.replace(t, feature=_resolve(task, t.feature, labels))
                    for t in ts] for k, ts in read_labels(labels).items()}
        scores = Scores()
        for r in chosen:
            key = (r["participant"], r["query_id"])
            if r["text"] and key in gold:
                pred, _ = backend.explain(r["text"], task)
                scores.add(gold[key], pred)
        out["llm"] = scores.table()
    return out


def _resolve(task, name: str, labels) -> str:
    """The task's feature name for a labeller's ``name`` (any name ``resolve`` accepts)."""
    try:
        return task.resolve(name).name
    except KeyError as e:
        raise ConfigError(f"{labels}: {e.args[0]}") from None


def report_markdown(rep: dict[str, Any]) -> str:
    pct = lambda x: "-" if x is None else f"{100 * x:.1f}%"  # noqa: E731
    words = "-" if rep["mean_text_words"] is None else f"{rep['mean_text_words']:.1f}"
    lines = ["| measure | value |", "|---|---|",
             f"| participants | {rep['participants']} |",
             f"| finished answers | {rep['answers']} |",
             f"| unfinished (choice without text yet) | {rep['unfinished']} |",
             f"| share of 'none' | {pct(rep['share_none'])} |",
             f"| A/B answers with a text | {pct(rep['share_with_text'])} |",
             f"| words per text (mean) | {words} |",
             f"| attention checks passed | {rep['attention_passed']} of {rep['attention_checks']} |"]
    if "llm" in rep:
        t = rep["llm"]
        lines += ["", f"LLM metrics on the study's own texts ({t['lines']} texts with labels):", "",
                  "| feature accuracy | feature false positives | sentiment | magnitude | exact |",
                  "|---|---|---|---|---|",
                  f"| {pct(t['feature_accuracy'])} | {pct(t['feature_false_positive_rate'])} | "
                  f"{pct(t['sentiment_accuracy'])} | {pct(t['magnitude_accuracy'])} | "
                  f"{pct(t['exact_triple_recall'])} |"]
    return "\n".join(lines)


__all__ = ["build_queries", "train", "export_csv", "report", "report_markdown"]
