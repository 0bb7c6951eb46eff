"""The labelling server under a study's load, through crashes (docs/reliability.md).

    python benchmarks/feedback_load.py [--participants 40] [--pairs 6] [--kills 3]
        [--idle 40] [--json OUT]

Starts ``predilect feedback serve`` (loopback), enrols the participants, and lets each answer
every query from its own thread as fast as the server replies: it asks ``/api/progress`` where
it is, posts the answer (a choice, and a text on every other query), and on a connection error
asks again once the server is back. Meanwhile ``--idle`` connections sit open (half of them
having sent half a request's headers), and the server is killed with SIGKILL ``--kills`` times
(at 25%, 50%, 75% of the answers) and started again on the same database. At the end every
acknowledged answer must be stored exactly once, as it was sent, and nothing else.

Prints a table: answers, acknowledged, stored, duplicates, lost, restarts, p50/p99 latency of
an acknowledged answer (one POST, in ms), and the wall time.
"""

from __future__ import annotations

import argparse
import http.client
import json
import random
import signal
import socket
import sqlite3
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def serve(qdir: Path, db: Path, port: int) -> subprocess.Popen:
    p = subprocess.Popen([sys.executable, "-m", "predilect_jax.cli", "feedback", "serve",
                          "--queries", str(qdir), "--answers", str(db), "--port", str(port)],
                         cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    for _ in range(300):
        try:
            urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=1)
            return p
        except (urllib.error.URLError, ConnectionError, TimeoutError):
            if p.poll() is not None:
                raise RuntimeError(f"server exited: {p.stderr.read().decode()[-2000:]}")
            time.sleep(0.05)
    p.kill()
    raise RuntimeError("server did not start in 15 s")


def _call(port: int, method: str, path: str, body: dict | None = None) -> dict:
    req = urllib.request.Request(f"http://127.0.0.1:{port}{path}", method=method,
                                 data=None if body is None else json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=10) as r:
        return json.loads(r.read())


def participant(pid: str, key: str, port: int, rng: random.Random, acked: list, latencies: list,
                errors: list, lock: threading.Lock, deadline: float) -> None:
    while time.time() < deadline:
        try:
            prog = _call(port, "GET", f"/api/progress?participant={pid}&key={key}")
            qid = prog.get("next")
            if qid is None:
                return
            n = int(qid[1:]) if qid[1:].isdigit() else 0
            choice = rng.choice(["A", "B", "none"])
            answer = {"participant": pid, "key": key, "query_id": qid, "choice": choice,
                      "text": f"{pid} on {qid}: it was slow"
                      if n % 2 == 0 and choice != "none" else ""}
            t0 = time.perf_counter()
            reply = _call(port, "POST", "/api/answer", answer)
            took = time.perf_counter() - t0
            with lock:
                acked.append({k: answer[k] for k in ("participant", "query_id", "choice",
                                                       "text")})
                latencies.append(took)
                assert reply.get("done") is not None
        except urllib.error.HTTPError as e:
            body = e.read().decode(errors="replace")[:200]
            if e.code == 409:  # answered before a crash hid the reply: progress moves on
                continue
            with lock:
                errors.append(f"{pid}: HTTP {e.code} {body}")
            return
        except (urllib.error.URLError, http.client.HTTPException, OSError):
            time.sleep(0.05)  # the server is down, or died mid-reply: ask again once it is back


def idle_connections(port: int, n: int) -> list[socket.socket]:
    """``n`` open connections: half send nothing, half half a request's headers."""
    out = []
    for i in range(n):
        try:
            s = socket.create_connection(("127.0.0.1", port), timeout=5)
            if i % 2:
                s.sendall(b"POST /api/answer HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Ty")
            out.append(s)
        except OSError:
            pass
    return out


def run_load(workdir: Path, participants: int = 40, pairs: int = 6, kills: int = 3,
             idle: int = 40, seed: int = 0, timeout: float = 240.0) -> dict:
    from predilect_jax.feedback import queries as queries_lib
    from predilect_jax.feedback.store import enroll

    workdir.mkdir(parents=True, exist_ok=True)
    qdir = workdir / "queries"
    if not (qdir / "queries.json").exists():
        queries_lib.export(qdir, num_pairs=pairs, segment_length=10, seed=1, scale=10)
    db, port = workdir / "answers.db", free_port()
    pids = [f"p{i:02d}" for i in range(participants)]
    keys = enroll(db, pids)
    total = participants * pairs
    acked, latencies, errors, lock = [], [], [], threading.Lock()
    server = serve(qdir, db, port)
    sockets = idle_connections(port, idle)
    t0 = time.time()
    threads = [threading.Thread(target=participant, daemon=True, args=(
        pid, keys[pid], port, random.Random(seed * 1000 + i), acked, latencies, errors, lock,
        t0 + timeout)) for i, pid in enumerate(pids)]
    for t in threads:
        t.start()
    restarts = 0
    try:
        for k in range(kills):
            while len(acked) < total * (k + 1) / (kills + 1) and any(t.is_alive()
                                                                     for t in threads):
                time.sleep(0.01)
            server.send_signal(signal.SIGKILL)
            server.wait()
            server = serve(qdir, db, port)
            restarts += 1
            sockets += idle_connections(port, idle)
        for t in threads:
            t.join(max(t0 + timeout - time.time(), 0.1))
    finally:
        server.send_signal(signal.SIGKILL)
        server.wait()
        for s in sockets:
            s.close()
    wall = time.time() - t0
    with sqlite3.connect(db) as c:
        rows = c.execute("SELECT participant, query_id, choice, text FROM answers").fetchall()
    stored = [dict(zip(("participant", "query_id", "choice", "text"), (*r[:3], r[3] or "")))
              for r in rows]  # no text is stored as NULL
    keys_stored = [(r["participant"], r["query_id"]) for r in stored]
    by_key = {(r["participant"], r["query_id"]): r for r in stored}
    lost = [a for a in acked if by_key.get((a["participant"], a["query_id"])) != a]
    lat = sorted(latencies)
    pct = lambda q: 1000 * lat[min(len(lat) - 1, int(q * len(lat)))] if lat else None  # noqa
    return {"participants": participants, "queries_each": pairs, "answers": total,
            "acknowledged": len(acked), "stored": len(stored),
            "duplicates": len(keys_stored) - len(set(keys_stored)), "lost": len(lost),
            "unfinished": total - len(set(keys_stored)), "restarts": restarts,
            "idle_connections": idle * (restarts + 1), "errors": errors[:5],
            "lost_examples": [(a, by_key.get((a["participant"], a["query_id"])))
                              for a in lost[:3]],
            "p50_ms": pct(0.50), "p99_ms": pct(0.99), "wall_seconds": wall}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--participants", type=int, default=40)
    ap.add_argument("--pairs", type=int, default=6)
    ap.add_argument("--kills", type=int, default=3)
    ap.add_argument("--idle", type=int, default=40)
    ap.add_argument("--workdir", default=None, help="default: a fresh temporary folder")
    ap.add_argument("--json", default=None, help="also write the row to this file")
    args = ap.parse_args(argv)
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        row = run_load(Path(args.workdir or tmp), args.participants, args.pairs, args.kills,
                       args.idle)
    cols = ["participants", "answers", "acknowledged", "stored", "duplicates", "lost",
            "restarts", "idle_connections", "p50_ms", "p99_ms", "wall_seconds"]
    print("| " + " | ".join(cols) + " |")
    print("|" + "---|" * len(cols))
    print("| " + " | ".join(f"{row[c]:.1f}" if isinstance(row[c], float) else str(row[c])
                            for c in cols) + " |")
    if args.json:
        Path(args.json).write_text(json.dumps(row, indent=2) + "\n")
    return 0 if row["lost"] == row["duplicates"] == row["unfinished"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
