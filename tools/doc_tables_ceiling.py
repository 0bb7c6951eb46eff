"""The tables of experiments/results/ceiling/README.md, generated from the folder's committed
``summary.json``, ``selection.json`` (``experiments/ceiling.py``) and each sweep folder's
``diagnosis.json`` (loaded by tools/doc_tables.py, which writes and checks them).

- ``ceiling-FOLDER``: per setting and method, the normalised final return at each budget
  with its 95% interval, and the two anchors;
- ``ceiling-selection``: each folder's score per setting and what the declared rule makes of
  it;
- ``ceiling-diagnosis-FOLDER``: what caps the runs, per group (defaults and the best
  setting): true and learned return over training, reward accuracy and Spearman on the
  policy's own pairs, coverage of the key event.
"""

from __future__ import annotations

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CEILING = Path("experiments/results/ceiling")
DOCS = (str(CEILING / "README.md"), "README.md")
ENV_ORDER = ("target", "social_nav", "reacher", "halfcheetah", "walker2d")


def _json(root: Path, rel):
    return json.loads((root / rel).read_text())


def _table(header: list[str], rows: list[list[str]]) -> str:
    return "\n".join(["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
                     + ["| " + " | ".join(r) + " |" for r in rows])


def _cell(r: dict | None) -> str:
    if r is None:
        return "-"
    lo, hi = r["normalised_ci95"]
    text = f"{r['normalised']:.2f} [{lo:.2f}, {hi:.2f}]"
    return f"**{text}**" if r["normalised"] >= 0.8 and lo > 0.7 else text


def folder_table(folder: str):
    def table(root: Path) -> str:
        rows = [r for r in _json(root, CEILING / "summary.json") if r["folder"] == folder]
        if not rows:
            return "(no rows: the folder has not run yet)"
        budgets = sorted({r["queries"] for r in rows})
        by = {(r["setting"], r["method"], r["queries"]): r for r in rows}
        settings = sorted({r["setting"] for r in rows}, key=lambda s: (s != "defaults", s))
        body = [[f"`{s}`", m] + [_cell(by.get((s, m, q))) for q in budgets]
                for s in settings for m in ("baseline", "predilect")]
        r0 = rows[0]
        body.append(["anchors", "random / ppo-true"] + [
            f"{r0['random_return']:.2f} / {r0['ppo_true_return']:.2f}"] * len(budgets))
        return _table(["setting", "method"] + [f"{q} queries" for q in budgets], body)
    return table


def defaults_table(root: Path) -> str:
    """The defaults' row of every env: baseline and predilect at each budget, from round 1's
    folders (``sel-ENV``; later rounds rerun the defaults beside their settings)."""
    rows = [r for r in _json(root, CEILING / "summary.json")
            if r["setting"] == "defaults" and r["folder"].startswith("sel-")]
    budgets = sorted({r["queries"] for r in rows})
    by = {(r["env"], r["method"], r["queries"]): r for r in rows}
    envs = [e for e in ENV_ORDER if any(r["env"] == e for r in rows)]
    body = [[e, f"{by[(e, 'baseline', budgets[0])]['steps'] // 1000}k", m]
            + [_cell(by.get((e, m, q))) for q in budgets]
            for e in envs for m in ("baseline", "predilect")]
    return _table(["env", "steps", "method"] + [f"{q} queries" for q in budgets], body)


def selection_table(root: Path) -> str:
    sel = _json(root, CEILING / "selection.json")
    body = []
    for s in sorted(sel, key=lambda s: (ENV_ORDER.index(s["env"]), s["group"])):
        top = sorted(s["scores"].items(), key=lambda kv: -kv[1])
        scores = "; ".join(f"`{k}` {v:.2f}" for k, v in top)
        if "chosen" in s:
            verdict = f"chosen: `{s['chosen']}`"
        elif "confirmed" in s:
            lo, hi = s["difference_ci95"]
            verdict = (f"`{s['candidate']}` - defaults {s['difference']:+.2f} "
                       f"[{lo:+.2f}, {hi:+.2f}]: "
                       + ("confirmed" if s["confirmed"] else "not confirmed"))
        else:
            verdict = "-"
        body.append([", ".join(f"`{f}`" for f in s["folders"]), scores, verdict])
    return _table(["folders", "score per setting (mean normalised return, 6 cells)",
                   "rule"], body)


def _phases(v: list | None, digits: int = 2) -> str:
    if not v or all(x is None for x in v):
        return "-"
    return " / ".join("-" if x is None else f"{x:.{digits}f}" for x in v)


def _static(root: Path, folder: str) -> list[str]:
    """The static settings a folder's sweep ran with, named as ``experiments/ceiling.py``
    names them (``session_spread=1``...)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("ceiling", ROOT / "experiments/ceiling.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.static_settings(_json(root, CEILING / folder / "sweep.json")["train"])


def diagnosis_table(folder: str, budgets=(25, 400), methods=("baseline", "predilect"),
                    best: str | None = None):
    """``best``: the setting shown beside the folder's own base (its runs without a grid
    setting); default: the best-scoring setting of the folder's selection group among those
    the folder ran. Settings are named with the folder's static ones."""
    def table(root: Path) -> str:
        d = _json(root, CEILING / folder / "diagnosis.json")
        static = _static(root, folder)
        groups = d["groups"]

        def label(parts: list[str]) -> str:
            settings = {k: float(v) for k, v in (p.split("=") for p in parts)}
            on = [f"{k}={v:g}" for k, v in settings.items() if v]
            return " ".join(on + static) or "defaults"

        by = {}
        for name, g in groups.items():
            parts = name.split("-")
            if len(parts) >= 2 and parts[1].startswith("q") and parts[0] != "ppo":
                by[(parts[0], parts[1][1:], label(parts[2:]))] = g
        present = {k[2] for k in by}
        base = label([])
        sel = [s for s in _json(root, CEILING / "selection.json") if folder in s["folders"]]
        scores = sel[0]["scores"] if sel else {}
        shown = best or max((k for k in present if k in scores), key=scores.get, default=base)
        body = []
        for setting in dict.fromkeys((base, shown)):
            for m in methods:
                for q in budgets:
                    g = by.get((m, str(q), setting))
                    if g is None:
                        continue
                    body.append([f"`{setting}`", f"{m}-{q}", _phases(g["episode_return"]),
                                 _phases(g["learned_return"], 1),
                                 _phases(g["reward_accuracy"]), _phases(g["reward_spearman"]),
                                 _phases(g["labelled_event_fraction"]),
                                 _phases(g["segment_event_fraction"])])
        ppo = groups.get("ppo-true-q0")
        if ppo:
            body.append(["", "ppo-true", _phases(ppo["episode_return"]), "-", "-", "-", "-",
                         _phases(ppo["segment_event_fraction"])])
        return _table(["setting", "run", "true return", "learned return", "accuracy (own "
                       "pairs)", "Spearman", "labelled with event", "policy segments with "
                       "event"], body)
    return table


def _folders() -> list[str]:
    root = Path(__file__).resolve().parents[1]
    return sorted(p.parent.name for p in (root / CEILING).glob("*/summary.json"))


TABLES = {"ceiling-selection": selection_table, "ceiling-defaults": defaults_table,
          "readme-ceiling": defaults_table,  # the same table, on the README's front page
          "ceiling-probe-explore": diagnosis_table("probes/explore-social_nav-cpu", (100,),
                                                   ("baseline",), "explore=1")}
for _f in _folders():
    TABLES[f"ceiling-{_f}"] = folder_table(_f)
    TABLES[f"ceiling-diagnosis-{_f}"] = diagnosis_table(_f)
