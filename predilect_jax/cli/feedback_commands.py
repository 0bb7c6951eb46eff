"""``predilect feedback ...``: queries, serve, participants, train, export, report."""

from __future__ import annotations

import json
import sys
from pathlib import Path


def _port(text: str) -> int:
    import argparse

    if not (text.isdigit() and 1 <= int(text) <= 65535):
        raise argparse.ArgumentTypeError(f"--port = {text!r}: must be an integer in [1, 65535]")
    return int(text)


def _base_url(text: str, usage_error) -> str:
    from urllib.parse import urlsplit

    u = urlsplit(text)
    if u.scheme not in ("http", "https") or not u.netloc or u.query or u.fragment:
        raise usage_error(f"--url {text!r}: give the site's base, e.g. https://study.example.org")
    return text.rstrip("/")


def _participants(args, usage_error) -> int:
    """``feedback participants``: enrolls ``--add`` and prints every participant's link."""
    from predilect_jax.feedback import server, store

    if not (args.answers or args.queries):
        raise usage_error("feedback participants: give --answers DB (or --queries DIR for "
                          "DIR/answers.db)")
    if args.new_key and not args.add:
        raise usage_error("--new-key: name the participants with --add NAME")
    db = args.answers or str(Path(args.queries) / "answers.db")
    base = _base_url(args.url, usage_error)
    if args.add:
        keys = store.enroll(db, args.add, new_key=args.new_key)
    else:
        keys = store.participant_keys(db)
    if not keys:
        print(f"no participants enrolled in {db}; add them with --add NAME", file=sys.stderr)
    for pid, key in keys.items():
        print(f"participant {pid}: {server.link(base, pid, key)}")
    return 0


def add_commands(sub, positive_int) -> None:
    fb = sub.add_parser("feedback", help="human feedback: query videos, labelling server, "
                                         "training from answers")
    fs = fb.add_subparsers(dest="feedback_command", parser_class=type(fb))

    q = fs.add_parser("queries", help="sample segment pairs and render them to videos")
    q.add_argument("--out", required=True, help="new folder for queries.json, segments and videos")
    q.add_argument("--env", default="social_nav", help="task (default: social_nav)")
    q.add_argument("--pairs", type=positive_int("--pairs"), default=20,
                   help="query pairs (default: 20, the paper's per participant)")
    q.add_argument("--segment-length", type=positive_int("--segment-length"), default=50,
                   help="steps per segment (default: 50)")
    q.add_argument("--policy", default="mixed", help="mixed (social_nav: towards the star with "
                   "per-segment noise; other envs: random) | random (default: mixed)")
    q.add_argument("--run", default=None, metavar="SWEEP_DIR",
                   help="act with a trained run of this sweep folder (its newest checkpoint)")
    q.add_argument("--run-name", default=None,
                   help="which run of --run, e.g. ppo-true-q0-s0 (default: the first)")
    q.add_argument("--select", default="uniform",
                   help="uniform | disagreement (the pairs the run's reward-model ensemble "
                        "disagrees on most; needs --run) (default: uniform)")
    q.add_argument("--format", default="gif", help="gif | webp (default: gif)")
    q.add_argument("--seed", type=int, default=0)

    s = fs.add_parser("serve", help="the labelling web app")
    s.add_argument("--queries", required=True, help="query folder (from `feedback queries`)")
    s.add_argument("--answers", default=None,
                   help="SQLite answer database (default: QUERIES/answers.db)")
    s.add_argument("--host", default="127.0.0.1", help="bind address (default: 127.0.0.1)")
    s.add_argument("--port", type=_port, default=8000)
    s.add_argument("--attention-check", action="store_true",
                   help="add one pair showing the same video twice (expected answer: none)")
    s.add_argument("--allow-host", action="append", default=[], metavar="NAME",
                   help="also serve requests for this host name (e.g. the public name behind "
                        "a reverse proxy); repeatable (default: the bound address, and "
                        "localhost / 127.0.0.1 / ::1 when bound to loopback)")
    s.add_argument("--participant", action="append", default=[], metavar="NAME",
                   help="enroll this participant before serving (an enrolled one keeps its "
                        "key); repeatable. Every enrolled participant's link is printed")
    s.add_argument("--url", default=None,
                   help="base of the printed links (default: http://HOST:PORT)")

    p = fs.add_parser("participants", help="enroll participants and print their study links")
    p.add_argument("--answers", default=None,
                   help="SQLite answer database (default: QUERIES/answers.db)")
    p.add_argument("--queries", default=None, help="query folder (for the default --answers)")
    p.add_argument("--add", nargs="+", default=[], metavar="NAME",
                   help="enroll these participants (an enrolled one keeps its key)")
    p.add_argument("--new-key", action="store_true",
                   help="give the --add participants new keys: their old links stop working "
                        "(their answers are kept)")
    p.add_argument("--url", default="http://127.0.0.1:8000",
                   help="base of the printed links (default: http://127.0.0.1:8000)")

    t = fs.add_parser("train", help="train a reward model once on the answers, then PPO on it")
    t.add_argument("--answers", required=True, help="SQLite answer database")
    t.add_argument("--queries", required=True, help="the query folder the answers refer to")
    t.add_argument("--run", required=True, metavar="DIR", help="folder for the run folder")
    t.add_argument("--method", default="predilect", help="predilect | baseline | llm-only")
    t.add_argument("--preset", default="paper", help="paper | smoke (default: paper)")
    t.add_argument("--steps", type=positive_int("--steps"), default=None,
                   help="PPO env steps (default: the preset's, 500k for social_nav)")
    t.add_argument("--seeds", type=positive_int("--seeds"), default=1)
    t.add_argument("--none", default="tie", help="what a 'none' answer becomes: tie | drop")
    t.add_argument("--backend", default="offline", help="offline | openai (default: offline)")
    t.add_argument("--cache", default=None, metavar="DIR",
                   help="language cache (default: beside the answer database)")
    t.add_argument("--vocab", default=None, metavar="FILE",
                   help="a TOML or JSON file of words for the task's features (docs/language.md)")

    e = fs.add_parser("export", help="write every answer as CSV")
    e.add_argument("--answers", required=True)
    e.add_argument("--out", default=None, help="CSV file (default: standard output)")

    r = fs.add_parser("report", help="counts like the paper's and, with labels, LLM metrics")
    r.add_argument("--answers", required=True)
    r.add_argument("--queries", default=None, help="query folder (needed with --labels)")
    r.add_argument("--labels", default=None, metavar="CSV",
                   help="a labeller's triples: participant,query_id,feature,sentiment,value")
    r.add_argument("--backend", default="offline")
    r.add_argument("--vocab", default=None, metavar="FILE",
                   help="a TOML or JSON file of words for the task's features (docs/language.md)")
    r.add_argument("--json", action="store_true", help="print JSON instead of a table")


def run(args, usage_error) -> int:
    if args.feedback_command == "queries":
        import os

        # MuJoCo reads MUJOCO_GL once, when first imported (ppo imports it through envs)
        os.environ.setdefault("MUJOCO_GL", "egl")
    from predilect_jax.feedback.store import AnswerError
    from predilect_jax.config import ConfigError

    cmd = args.feedback_command
    if cmd is None:
        raise usage_error("feedback: give a command: queries, serve, participants, train, "
                          "export, report")
    try:
        if cmd == "queries":
            from predilect_jax.feedback import queries

            out = queries.export(args.out, args.env, args.pairs, args.segment_length, args.seed,
                                 args.policy, args.format, run=args.run,
                                 run_name=args.run_name, select=args.select)
            print(f"{args.pairs} query pairs in {out}")
            return 0
        if cmd == "serve":
            from predilect_jax.feedback import server

            db = args.answers or str(Path(args.queries) / "answers.db")
            server.serve(args.queries, db, args.host, args.port, args.attention_check,
                         allow_hosts=args.allow_host, participants=args.participant,
                         url=_base_url(args.url, usage_error) if args.url else None)
            return 0
        if cmd == "participants":
            return _participants(args, usage_error)
        from predilect_jax.feedback import study

        if cmd == "export":
            try:
                n = study.export_csv(args.answers, args.out or sys.stdout)
            except OSError as e:
                raise usage_error(f"--out {args.out!r}: {e.strerror or e}") from None
            if args.out:
                print(f"{n} answers written to {args.out}")
            return 0
        if cmd == "report":
            backend = None
            if args.labels:
                from predilect_jax.language.backends import BACKENDS, make_backend

                if args.backend not in BACKENDS:
                    raise usage_error(f"--backend {args.backend!r} is unknown; allowed: "
                                      f"{', '.join(BACKENDS)}")
                backend = make_backend(args.backend)
            rep = study.report(args.answers, args.queries, args.labels, backend)
            print(json.dumps(rep, indent=2) if args.json else study.report_markdown(rep))
            return 0
        if cmd == "train":
            from predilect_jax.cli.display import SweepDisplay

            display = SweepDisplay(quiet=False, folder=Path(args.run))
            with display:
                out = study.train(args.queries, args.answers, args.run, args.method,
                                  args.preset, args.steps, args.seeds, args.none, args.backend,
                                  args.cache, progress=display)
            display.final(out["summary"], out["timing"])
            print(f"run folder: {out['folder']} (plot it with `predilect plot {out['folder']}`)")
            return 0
    except (AnswerError, ConfigError, ValueError) as e:
        raise usage_error(str(e)) from None
    raise usage_error(f"feedback: unknown command {cmd!r}")
