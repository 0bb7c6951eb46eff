"""A short study on the simulated social-navigation scene, through the real labelling server.

  python experiments/feedback_study.py --out runs/study --pairs 40 --participants 2 \
      --per-participant 20 --steps 500000 --seeds 3

1. exports query pairs (`predilect feedback queries`);
2. starts `predilect feedback serve` and lets scripted participants answer over HTTP
   (`POST /api/answer`): they prefer the segment with the higher true return (wrong with
   probability ``--error``, "none" when the returns are within ``--tie``), and with probability
   ``--text-rate`` explain it with a sentence from a small pool, picked by the feature that
   differs most between the two segments;
3. takes screenshots of the labelling pages with Chromium (if present) for the docs;
4. prints the study report, then trains from the answers (`predilect feedback train`) with
   PREDILECT and with the baseline, and prints the reward model's accuracy on held-out teacher
   pairs: ``--heldout-pairs`` new pairs of the study's policy (another seed, never shown),
   ordered by their true returns, and the trainer's ``reward_accuracy`` (fresh pairs of the
   current PPO policy, labelled by the simulated teacher).
"""

from __future__ import annotations

import argparse
import json
import random
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

POOL = {  # (feature, preferred segment's value was higher) -> sentences
    ("human_distance", True): ["it kept its distance from the people",
                               "it stayed away from the humans", "it gave people more space"],
    ("human_distance", False): ["it went close to people but still did better",
                                "it passed near the humans"],
    ("goal_distance", False): ["it got closer to the star", "it went straight for the star",
                               "it reached the goal"],
    ("goal_distance", True): ["it stayed away from the star but was safer"],
    ("speed", True): ["it moved faster", "it was quicker"],
    ("speed", False): ["it moved slowly and carefully", "it was calmer and slower"],
}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(qdir: Path, db: Path) -> tuple[subprocess.Popen, int]:
    """`predilect feedback serve` on a free port, once it answers."""
    port = free_port()
    server = subprocess.Popen([sys.executable, "-m", "predilect_jax.cli", "feedback", "serve",
                               "--queries", str(qdir), "--answers", str(db), "--port", str(port)])
    for _ in range(300):
        try:
            urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=1)
            break
        except OSError:
            time.sleep(0.1)
    return server, port


def post(port, body):
    req = urllib.request.Request(f"http://127.0.0.1:{port}/api/answer",
                                 data=json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json"})
    return json.loads(urllib.request.urlopen(req, timeout=30).read())


def scripted_answer(arrays, i, rng, error, tie, text_rate, names):
    ret = arrays["true_reward"][i].sum(-1)  # [2]
    if abs(ret[0] - ret[1]) < tie:
        return "none", None
    first = ret[0] > ret[1]
    if rng.random() < error:
        first = not first
    choice = "A" if first else "B"
    if rng.random() >= text_rate:
        return choice, ""
    p, o = (0, 1) if first else (1, 0)
    f = arrays["features"][i]  # [2, L, F]
    scale = f.reshape(-1, f.shape[-1]).std(0) + 1e-6
    diff = (f[p].mean(0) - f[o].mean(0)) / scale
    k = int(np.argmax(np.abs(diff)))
    return choice, rng.choice(POOL[(names[k], bool(diff[k] > 0))])


def screenshots(port, out_dir: Path, key: str) -> list[Path]:
    import shutil

    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        print("no screenshots: the playwright package is missing")
        return []
    chromium = shutil.which("chromium")
    if chromium is None:
        print("no screenshots: no chromium on PATH")
        return []
    args = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync"]
    out_dir.mkdir(parents=True, exist_ok=True)
    shots = [out_dir / "feedback-choice.png", out_dir / "feedback-text.png"]
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=chromium, args=args)
        page = b.new_page(viewport={"width": 1100, "height": 620})
        page.goto(f"http://127.0.0.1:{port}/study?participant=screenshot&key={key}")
        page.wait_for_timeout(1500)  # let the videos play a little
        page.screenshot(path=str(shots[0]))
        page.click("#choose-A")
        page.fill("textarea[name=text]", "It kept its distance from the people and still got "
                                         "to the star.")
        page.wait_for_timeout(1500)
        page.screenshot(path=str(shots[1]))
        b.close()
    return shots


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="runs/study")
    ap.add_argument("--pairs", type=int, default=40)
    ap.add_argument("--participants", type=int, default=2)
    ap.add_argument("--per-participant", type=int, default=20)
    ap.add_argument("--error", type=float, default=0.1)
    ap.add_argument("--tie", type=float, default=0.02)
    ap.add_argument("--text-rate", type=float, default=0.8)
    ap.add_argument("--steps", type=int, default=500_000)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--preset", default="paper")
    ap.add_argument("--screenshots", default=None, help="folder for the page screenshots")
    ap.add_argument("--heldout-pairs", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()

    from predilect_jax.feedback import queries as queries_lib
    from predilect_jax.feedback import store, study

    out = Path(a.out)
    qdir, db = out / "queries", out / "answers.db"
    if not (qdir / "queries.json").exists():
        queries_lib.export(qdir, num_pairs=a.pairs, seed=a.seed)
    meta, arrays = queries_lib.load(qdir)
    names = meta["feature_names"]
    keys = store.enroll(db, [f"sim{k}" for k in range(a.participants)])
    server, port = start_server(qdir, db)
    try:
        rng = random.Random(a.seed)
        ids = [p["id"] for p in meta["pairs"]]
        print(f"labelling server on port {port}: {a.participants} scripted participants")
        for k in range(a.participants):
            start = (k * a.per_participant) % len(ids)
            mine = [ids[(start + j) % len(ids)] for j in range(a.per_participant)]
            for qid in mine:
                choice, text = scripted_answer(arrays, ids.index(qid), rng, a.error, a.tie,
                                               a.text_rate, names)
                body = {"participant": f"sim{k}", "key": keys[f"sim{k}"], "query_id": qid,
                        "choice": choice}
                if text is not None:
                    body["text"] = text
                try:
                    post(port, body)
                except urllib.error.HTTPError as e:
                    if e.code != 409:  # 409: answered in an earlier run of this script
                        raise
    finally:
        server.terminate()
        server.wait()
    if a.screenshots:  # on a server of their own, so the study's answers stay the study's
        shot_db = out / "screenshots.db"
        shot_db.unlink(missing_ok=True)
        shot_key = store.enroll(shot_db, ["screenshot"])["screenshot"]
        server, port = start_server(qdir, shot_db)
        try:
            for s in screenshots(port, Path(a.screenshots), shot_key):
                print(f"screenshot: {s}")
        finally:
            server.terminate()
            server.wait()
    rep = study.report(db)
    print(study.report_markdown(rep))
    print()
    heldout = out / "heldout"
    if not (heldout / "queries.json").exists():
        queries_lib.export(heldout, num_pairs=a.heldout_pairs, seed=a.seed + 7, videos=False)
    rows = []
    for method in ("predilect", "baseline"):
        res = study.train(qdir, db, out / "runs", method=method, preset=a.preset, steps=a.steps,
                          seeds=a.seeds, name=f"study-{method}")
        folder = res["folder"]
        from predilect_jax.runs import summary

        _, specs, data = summary.load(folder)
        acc = np.stack([data[s.name]["reward_accuracy"] for s in specs])  # [S, U]
        u = acc.shape[1]
        with np.errstate(invalid="ignore"):  # NaN before the reward model is trained
            first = np.nanmean(acc[:, : max(1, u // 10)], 1)
            last = np.nanmean(acc[:, -max(1, u // 10):], 1)
        summ = res["summary"][0]
        held = [study.pair_accuracy(folder, s.name, heldout, tie=a.tie) for s in specs]
        rows.append((method, folder, first, last, summ, held))
        (Path(folder) / "heldout.json").write_text(json.dumps({  # what the table below prints
            "method": method, "heldout_pairs": held[0]["pairs"],
            "runs": {s.name: {**h, "accuracy_first10": float(f), "accuracy_last10": float(la)}
                     for s, h, f, la in zip(specs, held, first, last)}}, indent=2) + "\n")
    print("| method | answers | seeds | held-out study pairs: accuracy | return correlation | "
          "current-policy pairs: accuracy, first 10% of updates | last 10% | final true return |")
    print("|---|---|---|---|---|---|---|---|")
    for method, folder, first, last, summ, held in rows:
        ret = summ["final_return_mean"]
        acc = [h["accuracy"] for h in held]
        cor = [h["return_correlation"] for h in held]
        print(f"| {method} | {summ['queries']} | {summ['seeds']} | {np.mean(acc):.3f} "
              f"({', '.join(f'{x:.2f}' for x in acc)}; {held[0]['pairs']} pairs) | "
              f"{np.mean(cor):.2f} | {first.mean():.3f} ({', '.join(f'{x:.2f}' for x in first)})"
              f" | {last.mean():.3f} | {'-' if ret is None else f'{ret:.2f}'} |")
        print(f"  folder: {folder}")


if __name__ == "__main__":
    main()
