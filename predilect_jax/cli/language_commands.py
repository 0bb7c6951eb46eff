"""The language commands of ``predilect``: explain, llm-eval, and ``--vocab`` files."""

from __future__ import annotations

import sys
from pathlib import Path

from predilect_jax.cli.argtypes import UsageError, _check_out, _check_out_file


def use_vocab_file(path: str | None) -> None:
    """Loads the ``--vocab`` file (None: none) for every task, or a one-line UsageError."""
    from predilect_jax.language.vocab import VocabError, load_vocab, use_vocab

    try:
        use_vocab(load_vocab(path) if path else None, source=path or "vocab")
    except VocabError as e:
        raise UsageError(str(e)) from None


def _backend(args):
    from predilect_jax.language.backends import BACKENDS, make_backend

    if args.backend not in BACKENDS:
        raise UsageError(f"--backend {args.backend!r} is unknown; allowed: {', '.join(BACKENDS)}")
    if args.cache:
        _check_out(args.cache, "--cache")
    return make_backend(args.backend, cache_dir=args.cache)


def cmd_explain(args) -> int:
    import json

    from predilect_jax.language.tasks import task_language

    try:
        task = task_language(args.env)
    except KeyError as e:
        raise UsageError(f"--env: {e.args[0]}") from None
    try:
        task = task.with_features(args.features, None)
    except KeyError as e:
        raise UsageError(f"--features: {e.args[0]}") from None
    from predilect_jax.language.limits import too_long

    if too_long(args.text):
        raise UsageError(f"the explanation: {too_long(args.text)}")
    triples, diag = _backend(args).explain(args.text, task)
    print(json.dumps({"task": args.env, "text": args.text,
                      "triples": [t.as_dict() for t in triples], "diagnostics": diag}, indent=2))
    return 0


def cmd_llm_eval(args) -> int:
    import json

    from predilect_jax.language.evaluate import evaluate

    path = Path(args.data)
    if not path.is_file():
        raise UsageError(f"--data {args.data!r}: no such file")
    if args.out:
        _check_out_file(args.out)
    backend = _backend(args)
    with open(path, encoding="utf-8", errors="replace") as f:
        scores, preds, errors = evaluate(f, backend)
    for e in errors:
        print(f"{path}:{e['line']}: skipped: {e['reason']}", file=sys.stderr)
    for line in getattr(backend, "set_aside", []):  # unusable cache entries, never used
        print(f"cache: {line}", file=sys.stderr)
    if args.out:
        with open(args.out, "w") as f:
            for p in preds:
                f.write(json.dumps(p) + "\n")
    if args.json:
        print(json.dumps({**scores, "skipped_lines": errors}, indent=2))
    else:
        print(_eval_headline(scores, args.backend))
        pct = lambda v: "-" if v is None else f"{100 * v:.2f}%"  # noqa: E731
        print("| task | items | feature accuracy | feature false positives | sentiment accuracy "
              "| magnitude accuracy | exact-triple recall | exact items |")
        print("|---|---|---|---|---|---|---|---|")
        rows = [("all", scores)] + (list(scores["per_task"].items())
                                    if len(scores["per_task"]) > 1 else [])
        for name, s in rows:
            print(f"| {name} | {s['items']} | {pct(s['feature_accuracy'])} | "
                  f"{pct(s['feature_false_positive_rate'])} | "
                  f"{pct(s['sentiment_accuracy'])} | {pct(s['magnitude_accuracy'])} | "
                  f"{pct(s['exact_triple_recall'])} | {pct(s['exact_item_accuracy'])} |")
    if not scores["items"]:
        return 1
    return 1 if scores["skipped"] and not args.allow_skips else 0


def _eval_headline(scores: dict, backend: str) -> str:
    """``M items: N scored, K skipped (reasons)``: what the scores below count."""
    line = (f"{scores['items']} items, backend {backend}: {scores['lines']} scored, "
            f"{scores['skipped']} skipped")
    if scores["skipped"]:
        kinds = list(scores["skip_reasons"].items())
        shown = "; ".join(f"{n} x {k}" for k, n in kinds[:3])
        more = f"; {len(kinds) - 3} more kinds" if len(kinds) > 3 else ""
        line += f" ({shown}{more}), counted as found nothing"
    if scores["backend_errors"]:
        line += f"; {scores['backend_errors']} backend errors, counted as found nothing"
    return line


