"""Answers of a study in SQLite (WAL mode), each committed before the page moves on.

One row per (participant, query): the choice (``A``, ``B`` or ``none``), the optional text, and
whether the participant is done with that query (after a choice of A or B the text page follows;
a choice of ``none`` asks for no text). Reopening the database resumes every participant.
"""

from __future__ import annotations

import re
import sqlite3
import threading
import time
from pathlib import Path

CHOICES = ("A", "B", "none")
MAX_TEXT = 2000  # characters
ATTENTION_ID = "attention"  # the attention-check pair (same video twice; expected: none)
_PARTICIPANT = re.compile(r"^[A-Za-z0-9_.-]{1,64}$")


class AnswerError(ValueError):
    """A request the store refuses; ``status`` is the HTTP status the server answers with."""

    def __init__(self, message: str, status: int = 422):
        super().__init__(message)
        self.status = status


def check_participant(pid: str) -> str:
    if not isinstance(pid, str) or not _PARTICIPANT.match(pid):
        raise AnswerError(f"participant id {pid!r}: use 1-64 letters, digits, '_', '-' or '.'")
    return pid


class AnswerStore:
    def __init__(self, path: str | Path, query_ids: list[str]):
        self.path = Path(path)
        self.query_ids = list(query_ids)
        self._known = set(self.query_ids)
        self._lock = threading.Lock()
        self._db = sqlite3.connect(self.path, check_same_thread=False, isolation_level=None)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=FULL")
        self._db.execute(
            "CREATE TABLE IF NOT EXISTS answers (participant TEXT NOT NULL, query_id TEXT NOT NULL,"
            " choice TEXT NOT NULL, text TEXT, done INTEGER NOT NULL, chosen_at REAL NOT NULL,"
            " done_at REAL, PRIMARY KEY (participant, query_id))")

    def close(self) -> None:
        self._db.close()

    # --- checks ---------------------------------------------------------------------------
    def _check_query(self, qid: str) -> None:
        if qid not in self._known:
            raise AnswerError(f"unknown query id {qid!r}", status=404)

    @staticmethod
    def _check_choice(choice: str) -> None:
        if choice not in CHOICES:
            raise AnswerError(f"choice {choice!r}: allowed: {', '.join(CHOICES)}")

    @staticmethod
    def _check_text(text: str | None) -> str:
        text = "" if text is None else text
        if not isinstance(text, str):
            raise AnswerError("text: must be a string")
        if len(text) > MAX_TEXT:
            raise AnswerError(f"text: {len(text)} characters; at most {MAX_TEXT}", status=413)
        return text.strip()

    # --- writes ---------------------------------------------------------------------------
    def choose(self, pid: str, qid: str, choice: str) -> None:
        """Records the choice; a later choice for the same query replaces an unfinished one."""
        check_participant(pid)
        self._check_query(qid)
        self._check_choice(choice)
        with self._lock:
            row = self._db.execute("SELECT done FROM answers WHERE participant=? AND query_id=?",
                                   (pid, qid)).fetchone()
            if row and row[0]:
                raise AnswerError(f"query {qid!r} is already answered by {pid!r}", status=409)
            self._db.execute(
                "INSERT OR REPLACE INTO answers VALUES (?, ?, ?, NULL, ?, ?, ?)",
                (pid, qid, choice, int(choice == "none"), time.time(),
                 time.time() if choice == "none" else None))

    def explain(self, pid: str, qid: str, text: str | None) -> None:
        """Records the text (may be empty) of a chosen query and closes it."""
        check_participant(pid)
        self._check_query(qid)
        text = self._check_text(text)
        with self._lock:
            row = self._db.execute("SELECT choice, done FROM answers WHERE participant=? AND "
                                   "query_id=?", (pid, qid)).fetchone()
            if row is None:
                raise AnswerError(f"query {qid!r}: choose A, B or none first", status=409)
            if row[1]:
                raise AnswerError(f"query {qid!r} is already answered by {pid!r}", status=409)
            self._db.execute("UPDATE answers SET text=?, done=1, done_at=? WHERE participant=? "
                             "AND query_id=?", (text, time.time(), pid, qid))

    def answer(self, pid: str, qid: str, choice: str, text: str | None = None) -> None:
        """Choice and text in one step (the JSON API); all checks before anything is stored."""
        check_participant(pid)
        self._check_query(qid)
        self._check_choice(choice)
        text = self._check_text(text)
        if choice == "none" and text:
            raise AnswerError("text: give none with a choice of 'none' (no video was preferred)")
        with self._lock:
            row = self._db.execute("SELECT done FROM answers WHERE participant=? AND query_id=?",
                                   (pid, qid)).fetchone()
            if row and row[0]:
                raise AnswerError(f"query {qid!r} is already answered by {pid!r}", status=409)
            now = time.time()
            self._db.execute("INSERT OR REPLACE INTO answers VALUES (?, ?, ?, ?, 1, ?, ?)",
                             (pid, qid, choice, None if choice == "none" else text, now, now))

    # --- reads ----------------------------------------------------------------------------
    def position(self, pid: str) -> tuple[int, str | None, str | None]:
        """(queries done, the next query id or None when finished, its pending choice or None)."""
        check_participant(pid)
        rows = dict((q, (c, d)) for q, c, d in self._db.execute(
            "SELECT query_id, choice, done FROM answers WHERE participant=?", (pid,)))
        done = sum(1 for q in self.query_ids if rows.get(q, (None, 0))[1])
        for q in self.query_ids:
            c, d = rows.get(q, (None, 0))
            if not d:
                return done, q, c
        return done, None, None

    def rows(self, pid: str | None = None) -> list[dict]:
        return _select(self._db, pid)


_COLUMNS = ("participant", "query_id", "choice", "text", "done", "chosen_at", "done_at")


def _select(db: sqlite3.Connection, pid: str | None = None) -> list[dict]:
    sql = f"SELECT {', '.join(_COLUMNS)} FROM answers"
    args: tuple = ()
    if pid is not None:
        sql, args = sql + " WHERE participant=?", (pid,)
    return [dict(zip(_COLUMNS, r)) for r in db.execute(sql + " ORDER BY participant, chosen_at",
                                                      args)]


def read_rows(path: str | Path) -> list[dict]:
    """All rows of an answer database (read-only; no query list needed)."""
    path = Path(path)
    if not path.exists():
        raise AnswerError(f"{path}: no such answer database", status=404)
    db = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    try:
        return _select(db)
    except sqlite3.DatabaseError as e:
        raise AnswerError(f"{path}: not an answer database ({e})") from None
    finally:
        db.close()
