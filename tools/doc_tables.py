"""The results tables of README.md and docs/, generated from the committed result files.

Each table sits between two markers in its markdown file::

    <!-- generated: NAME (tools/doc_tables.py) -->
    | ... |
    <!-- end generated -->

    .venv/bin/python tools/doc_tables.py            # rewrites every marked table
    .venv/bin/python tools/doc_tables.py --check    # exit 1, naming the tables that differ

The tables of this module are the README's and docs/'s query-efficiency and benchmark tables;
``doc_tables_*.py`` beside it add their own (each defines ``TABLES`` and the ``DOCS`` it
fills), and every one is written and checked by this command.

``tests/test_doc_tables.py`` runs the check, so a table cannot disagree with its files. A
multiplier is bold where it is at least 1.5 with its whole 95% interval above 1 (the
query-efficiency criterion); ">=" marks a lower bound (PREDILECT above the largest baseline
budget run), "<=" an upper one (below the smallest).
"""

from __future__ import annotations

import importlib.util
import json
import re
import sys
from pathlib import Path
from typing import Callable

ROOT = Path(__file__).resolve().parents[1]
QE = Path("experiments/results/query-efficiency")
QE_ARCHIVE = Path("experiments/archive/query-efficiency")  # the tanh-head target runs
DOCS = ("README.md", "docs/benchmarks.md", "docs/design.md", "docs/feedback.md")
BUDGETS = (10, 25, 50, 100)
MARK = re.compile(r"<!-- generated: (?P<name>[\w-]+) \(tools/doc_tables.py\) -->\n"
                  r"(?P<body>.*?)<!-- end generated -->", re.S)


def _json(root: Path, rel: str):
    return json.loads((root / rel).read_text())


def _qdir(root: Path, name: str) -> Path:
    """A query-efficiency sub-folder, relative to ``root``: archived or current."""
    return QE_ARCHIVE / name if (root / QE_ARCHIVE / name).is_dir() else QE / name


def _multipliers(root: Path, folder: str, score: str = "final true return",
                 method: str = "predilect") -> dict[int, dict]:
    return {r["queries"]: r for r in _json(root, QE / "multipliers.json")
            if r["folder"] == folder and r["score"] == score and r["method"] == method}


def _rl(root: Path, folder: str) -> dict[tuple[str, int], dict]:
    return {(r["method"], r["queries"]): r for r in _json(root, QE / "summary.json")
            if r["folder"] == folder}


def mult(r: dict | None) -> str:
    """A multiplier row as "2.39 [1.00, 3.75]", bold where >= 1.5 with the interval above 1."""
    if r is None:
        return ""
    lo, hi = r["multiplier_ci95"]
    mark = {"above": ">= ", "below": "<= "}.get(r["bound"], "")
    text = f"{mark}{r['multiplier']:.2f} [{lo:.2f}, {hi:.2f}]"
    return f"**{text}**" if r["multiplier"] >= 1.5 and lo > 1.0 else text


def _pm(x: float | None, ci: float | None, sign: bool = False) -> str:
    if x is None:
        return "-"
    return (f"{x:+.2f}" if sign else f"{x:.2f}") + ("" if ci is None else f" ± {ci:.2f}")


def _row(label: str, cells) -> str:
    return f"| {label} | " + " | ".join(cells) + " |"


def _header(first: str, budgets=BUDGETS) -> list[str]:
    return [f"| {first} | {budgets[0]} queries | " + " | ".join(str(q) for q in budgets[1:])
            + " |", "|---|" + "---|" * len(budgets)]


def _seeds(folder: str, seeds: int) -> str:
    first = int(folder.rsplit("-s", 1)[1])
    return f"{first}-{first + seeds - 1}"


def qe_target_linear(root: Path) -> str:
    """target, linear head: both methods' final returns, the paired difference and the
    multiplier on seeds 100-119, and the multiplier on fresh seeds 120-139."""
    rl = _rl(root, "rl-target-linear-s100")
    m, fresh = (_multipliers(root, "rl-target-linear-s100"),
                _multipliers(root, "rl-target-linear-s120"))
    seeds = rl[("baseline", BUDGETS[0])]["seeds"]
    top = max(next(iter(fresh.values()))["baseline_budgets"])
    lines = _header(f"final true return, {seeds} seeds")
    lines.append(_row("baseline", [_pm(rl[("baseline", q)]["score"],
                                       rl[("baseline", q)]["score_ci95"]) for q in BUDGETS]))
    lines.append(_row("PREDILECT", [_pm(rl[("predilect", q)]["score"],
                                        rl[("predilect", q)]["score_ci95"]) for q in BUDGETS]))
    lines.append(_row("PREDILECT - baseline, paired by seed", [
        _pm(rl[("predilect", q)]["paired_difference"],
            rl[("predilect", q)]["paired_difference_ci95"], sign=True) for q in BUDGETS]))
    lines.append(_row("**effective query multiplier** [95%]", [mult(m.get(q)) for q in BUDGETS]))
    lines.append(_row(f"multiplier on fresh seeds {_seeds('rl-target-linear-s120', seeds)} "
                      f"(baseline to {top})", [mult(fresh.get(q)) for q in BUDGETS]))
    return "\n".join(lines)


def qe_target_tanh(root: Path) -> str:
    """target, the paper's tanh head: the multiplier on seeds 0-19 and on fresh seeds 20-39."""
    lines = _header("multiplier [95%]")
    for folder, label in (("rl-target-s0", "seeds"), ("rl-target-s20", "fresh seeds")):
        m = _multipliers(root, folder)
        seeds = next(iter(m.values()))["seeds"]
        lines.append(_row(f"{label} {_seeds(folder, seeds)}", [mult(m.get(q)) for q in BUDGETS]))
    return "\n".join(lines)


def qe_target_bench(root: Path) -> str:
    """target's reward bench: per-step Pearson of learned and true reward, tanh and linear."""
    def pearson(folder: str) -> dict[tuple[str, int], float]:
        return {(r["method"], r["queries"]): r["pearson"]
                for r in _json(root, _qdir(root, folder) / "target-reward-bench" / "summary.json")}
    tanh, linear = pearson("bench"), pearson("bench-linear")
    lines = _header("per-step Pearson with the true reward")
    for label, table, method in (("baseline", tanh, "baseline"),
                                 ("PREDILECT (defaults)", tanh, "predilect"),
                                 ("oracle highlights", tanh, "oracle"),
                                 ("baseline, linear reward head", linear, "baseline"),
                                 ("PREDILECT, linear reward head", linear, "predilect")):
        lines.append(_row(label, [f"{table[(method, q)]:.2f}" for q in BUDGETS]))
    return "\n".join(lines)


def qe_social_reacher(root: Path) -> str:
    """social_nav and Reacher: PREDILECT's multiplier on the bench and in RL."""
    bench = lambda env, score: _multipliers(  # noqa: E731
        root, f"bench-gpu/{env}-reward-bench", score)
    rows = [("bench, held-out accuracy, social_nav", bench("social_nav", "accuracy")),
            ("bench, per-step Pearson, social_nav", bench("social_nav", "pearson")),
            ("bench, held-out accuracy, Reacher", bench("reacher", "accuracy"))]
    for folder in ("rl-social_nav-s0", "rl-social_nav-s20"):
        m = _multipliers(root, folder)
        rows.append((f"RL, social_nav, seeds {_seeds(folder, next(iter(m.values()))['seeds'])}",
                     m))
    lines = _header("PREDILECT's multiplier [95%]")
    lines += [_row(label, [mult(m.get(q)) for q in BUDGETS]) for label, m in rows]
    return "\n".join(lines)


def _recorded(root: Path, name: str) -> list[list[dict[str, str]]]:
    """The parsed tables of a ``benchmarks/record.py`` output."""
    return _json(root, f"benchmarks/results/{name}.json")["tables"]


def bench_env_throughput_cpu(root: Path) -> str:
    """CPU env steps/s of social_nav and target at 256 envs."""
    (rows,) = _recorded(root, "env_throughput-social_nav-cpu")
    lines = ["| env | parallel envs | env steps/s |", "|---|---|---|"]
    for r in rows:
        name = r["env"] if r["env"] != "target" else "target (baseline: the wrapper's own cost)"
        lines.append(f"| {name} | {r['parallel envs']} | {r['env steps/s']} |")
    return "\n".join(lines)


def bench_reward_steps_cpu(root: Path) -> str:
    """Full-batch against bucketed reward-model steps on the CPU."""
    (rows,) = _recorded(root, "reward_steps-target-cpu")
    cols = ("budget", "full-batch steps s", "bucketed steps s", "speed-up",
            "largest parameter difference")
    return "\n".join(["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
                     + ["| " + " | ".join(r[c] for c in cols) + " |" for r in rows])


def bench_ls_cap_physics(root: Path) -> str:
    """What the line-search cap of 4 changes in 100 random-action steps, per MJX env, beside
    a 1e-6 change of the initial joint velocities."""
    def sci(x: str) -> str:
        v = float(x)
        return "0" if v == 0 else f"{v:.1e}".replace("e-0", "e-")
    lines = ["| env | mean abs diff of the 100-step return | largest | mean abs obs diff at "
             "step 10 |", "|---|---|---|---|"]
    for env in ("halfcheetah", "walker2d", "reacher"):
        (rows,) = _recorded(root, f"ls_cap_check-{env}-cpu")
        by = {r["run"]: r for r in rows}
        for run, label in (("cap 4", f"{env}, cap 4"), ("model's cap, qvel + 1e-6",
                           f"{env}, cap 50 with every initial joint velocity moved by 1e-6")):
            r = by[run]
            lines.append(f"| {label} | {r['mean abs return diff']} | {r['largest']} | "
                         f"{sci(r['mean abs obs diff at step 10'])} |")
    return "\n".join(lines)


TABLES: dict[str, Callable[[Path], str]] = {
    "bench-env-throughput-cpu": bench_env_throughput_cpu,
    "bench-reward-steps-cpu": bench_reward_steps_cpu,
    "bench-ls-cap-physics": bench_ls_cap_physics,
    "qe-target-linear": qe_target_linear,
    "qe-target-tanh": qe_target_tanh,
    "qe-target-bench": qe_target_bench,
    "qe-social-reacher": qe_social_reacher,
}


def _plugins() -> tuple[str, ...]:
    """Merge the ``TABLES`` and ``DOCS`` of every ``doc_tables_*.py`` beside this file."""
    docs = list(DOCS)
    for path in sorted(Path(__file__).resolve().parent.glob("doc_tables_*.py")):
        spec = importlib.util.spec_from_file_location(path.stem, path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        clash = set(mod.TABLES) & set(TABLES)
        if clash:
            raise KeyError(f"{path.name} redefines tables {sorted(clash)}")
        TABLES.update(mod.TABLES)
        docs += [d for d in mod.DOCS if d not in docs]
    pages = sorted(str(d.relative_to(ROOT)) for d in (ROOT / "docs").glob("*.md"))
    return tuple(docs + [d for d in pages if d not in docs])  # every docs/ page


DOCS = _plugins()


def regions(text: str) -> list[tuple[str, str]]:
    """(name, body) of every generated table in a markdown text."""
    return [(m["name"], m["body"]) for m in MARK.finditer(text)]


def render(text: str, root: Path = ROOT) -> str:
    """``text`` with every generated table made anew from the files under ``root``."""
    def one(m):
        name = m["name"]
        if name not in TABLES:
            raise KeyError(f"unknown generated table {name!r}; known: {', '.join(TABLES)}")
        return (f"<!-- generated: {name} (tools/doc_tables.py) -->\n"
                f"{TABLES[name](root)}\n<!-- end generated -->")
    return MARK.sub(one, text)


def stale(root: Path = ROOT, docs=DOCS) -> list[str]:
    """"FILE: NAME" of every generated table that differs from what its files give."""
    out = []
    for doc in docs:
        text = (root / doc).read_text()
        fresh = dict(regions(render(text, root)))
        out += [f"{doc}: {name}" for name, body in regions(text) if fresh[name] != body]
    return out


def main(argv: list[str]) -> int:
    if argv == ["--check"]:
        bad = stale()
        for b in bad:
            print(f"stale: {b} (run: python tools/doc_tables.py)")
        return 1 if bad else 0
    if argv:
        print("usage: doc_tables.py [--check]", file=sys.stderr)
        return 2
    for doc in DOCS:
        path = ROOT / doc
        text = path.read_text()
        new = render(text)
        if new != text:
            path.write_text(new)
            print(f"rewrote {doc}: {', '.join(n for n, _ in regions(text))}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
