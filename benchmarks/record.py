"""Runs a benchmark command and keeps its raw output as JSON, so a figure a doc quotes has a
committed file behind it:

    python benchmarks/record.py benchmarks/results/env_throughput-social_nav-cpu.json -- \\
        python benchmarks/env_throughput.py --env social_nav --batch 256 --steps 200

The JSON holds the command, date, machine (CPU count, jax devices), git commit, exit status,
wall time, the whole stdout and stderr, and every markdown table of stdout parsed into rows
(header -> cell). The command's output is also passed through as it comes. Exit status: the
command's.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from predilect_jax.runs.results import git_commit, git_dirty  # noqa: E402


def tables(text: str) -> list[list[dict[str, str]]]:
    """The markdown tables of ``text``: per table, its rows as {header: cell}."""
    out, rows, header = [], [], None
    for line in text.splitlines() + [""]:
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.strip().startswith("|") and line.strip().endswith("|"):
            if header is None:
                header = cells
            elif not all(set(c) <= set("-: ") for c in cells):
                rows.append(dict(zip(header, cells)))
            continue
        if header is not None:
            out.append(rows)
        rows, header = [], None
    return out


def main(argv: list[str]) -> int:
    if len(argv) < 3 or argv[1] != "--":
        print("usage: record.py OUT.json -- COMMAND [ARG ...]", file=sys.stderr)
        return 2
    out, command = Path(argv[0]), argv[2:]
    if not out.parent.is_dir():
        print(f"record.py: {out.parent} does not exist", file=sys.stderr)
        return 2
    t0 = time.time()
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=os.getcwd())
    stdout, stderr = proc.communicate()
    sys.stdout.write(stdout)
    sys.stderr.write(stderr)
    record = {
        "command": " ".join(command), "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(),
                    "python": platform.python_version()},
        "git_commit": git_commit(), "git_dirty": git_dirty(),
        "exit_status": proc.returncode, "wall_seconds": round(time.time() - t0, 1),
        "tables": tables(stdout), "stdout": stdout, "stderr": stderr[-20000:],
    }
    out.write_text(json.dumps(record, indent=1) + "\n")
    print(f"recorded in {out}", file=sys.stderr)
    return proc.returncode


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
