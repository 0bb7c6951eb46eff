"""Answers of a study in SQLite (WAL mode), each committed before the page moves on.

One row per (participant, query), the pair being the table's primary key: the choice (``A``,
``B`` or ``none``), the optional text, and whether the participant is done with that query
(after a choice of A or B the text page follows; a choice of ``none`` asks for no text).
Reopening the database resumes every participant.

Every write is one ``BEGIN IMMEDIATE`` transaction that reads the row and writes it, so two
connections (two threads, or two processes on one file) never both store an answer for one
query: a finished answer is never changed, the same answer sent again is acknowledged with the
stored row, a different one is refused (409). A choice not yet explained may still change (the
participant went back); the text names the choice it explains and is refused if that is no
longer the stored one.

Participants are enrolled with a key (``participants`` table); every read or write of a
participant's answers needs it. A serving process holds ``DB.lock`` (``flock``), so a second
server on the same database is refused at start. The database, its ``-wal`` / ``-shm`` files
and the lock are created readable by their owner only (0600).
"""

from __future__ import annotations

import hmac
import os
import re
import secrets
import sqlite3
import threading
import time
from contextlib import contextmanager
from pathlib import Path

from predilect_jax.language.limits import MAX_TEXT_CHARS

CHOICES = ("A", "B", "none")
MAX_TEXT = MAX_TEXT_CHARS  # characters of an explanation, as everywhere else
ATTENTION_ID = "attention"  # the attention-check pair (same video twice; expected: none)
FILE_MODE = 0o600  # database, -wal, -shm and lock: owner only
_PARTICIPANT = re.compile(r"[A-Za-z0-9_.-]{1,64}")
_KEY = re.compile(r"[A-Za-z0-9_-]{16,128}")
_NO_KEY = secrets.token_urlsafe(24)  # compared against when a participant is not enrolled


class AnswerError(ValueError):
    """A request the store refuses; ``status`` is the HTTP status the server answers with."""

    def __init__(self, message: str, status: int = 422):
        super().__init__(message)
        self.status = status


def check_participant(pid: str) -> str:
    if not isinstance(pid, str) or not _PARTICIPANT.fullmatch(pid):
        raise AnswerError(f"participant id {pid!r}: use 1-64 letters, digits, '_', '-' or '.'")
    return pid


def check_string(name: str, value) -> str:
    """``value`` if it is a string that UTF-8 can encode (no lone surrogate), else 422."""
    if not isinstance(value, str):
        raise AnswerError(f"{name}: must be a string, not {type(value).__name__}")
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:
        raise AnswerError(f"{name}: not valid Unicode (a lone surrogate?)") from None
    return value


def make_key() -> str:
    """A participant's key: 32 URL-safe characters (192 random bits)."""
    return secrets.token_urlsafe(24)


# --- files ------------------------------------------------------------------------------------

def _owner_only(path: Path) -> None:
    """Narrows ``path`` to 0600 if it exists and is wider (a file of another user is left)."""
    try:
        if path.stat().st_mode & 0o777 != FILE_MODE:
            os.chmod(path, FILE_MODE)
    except (FileNotFoundError, PermissionError):
        pass


def _create_private(path: Path) -> None:
    """Creates ``path`` empty with mode 0600 unless it exists (then narrows it to 0600)."""
    try:
        os.close(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, FILE_MODE))
    except FileExistsError:
        pass
    _owner_only(path)


def _check_path(path: Path) -> None:
    if not path.parent.is_dir():
        raise AnswerError(f"{path}: folder {path.parent} does not exist (make it first)",
                          status=404)
    if path.is_dir():
        raise AnswerError(f"{path}: is a folder, not an answer database")


def connect(path: str | Path) -> sqlite3.Connection:
    """The answer database at ``path`` (created 0600 if new; its folder must exist)."""
    path = Path(path)
    _check_path(path)
    _create_private(path)  # SQLite gives -wal and -shm the database file's mode
    db = sqlite3.connect(path, timeout=10, check_same_thread=False, isolation_level=None)
    try:
        db.execute("PRAGMA journal_mode=WAL")
        db.execute("PRAGMA synchronous=FULL")
        db.execute(
            "CREATE TABLE IF NOT EXISTS answers (participant TEXT NOT NULL, query_id TEXT NOT NULL,"
            " choice TEXT NOT NULL, text TEXT, done INTEGER NOT NULL, chosen_at REAL NOT NULL,"
            " done_at REAL, PRIMARY KEY (participant, query_id))")
        db.execute("CREATE TABLE IF NOT EXISTS participants (participant TEXT PRIMARY KEY, "
                   "key TEXT NOT NULL, enrolled_at REAL NOT NULL)")
    except sqlite3.DatabaseError as e:
        db.close()
        raise AnswerError(f"{path}: not an answer database ({e})") from None
    for suffix in ("-wal", "-shm"):
        _owner_only(Path(f"{path}{suffix}"))
    return db


def lock(path: str | Path) -> int:
    """Takes ``PATH.lock`` (exclusive ``flock``) for a serving process; returns its descriptor.

    Refused with one line naming the holder's pid when another process holds it. The kernel
    releases the lock when the process ends, however it ends.
    """
    import fcntl

    _check_path(Path(path))
    lock_path = Path(f"{path}.lock")
    fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, FILE_MODE)
    _owner_only(lock_path)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
        os.close(fd)
        raise AnswerError(f"{path}: another labelling server (pid {holder}) is using this "
                          "answer database; stop it first", status=409) from None
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
    return fd


# --- the store --------------------------------------------------------------------------------

_COLUMNS = ("participant", "query_id", "choice", "text", "done", "chosen_at", "done_at")


class AnswerStore:
    """The answers of one study; ``exclusive=True`` (a server) also takes the lock file."""

    def __init__(self, path: str | Path, query_ids: list[str], exclusive: bool = False):
        self.path = Path(path)
        self.query_ids = list(query_ids)
        self._known = set(self.query_ids)
        self._lock = threading.RLock()
        self._lock_fd = lock(self.path) if exclusive else None
        try:
            self._db = connect(self.path)
        except BaseException:
            self._unlock()
            raise

    def close(self) -> None:
        self._db.close()
        self._unlock()

    def _unlock(self) -> None:
        if self._lock_fd is not None:
            os.close(self._lock_fd)  # closing the descriptor releases the flock
            self._lock_fd = None

    @contextmanager
    def _write(self):
        """One ``BEGIN IMMEDIATE`` transaction, committed (durably) before the block returns."""
        with self._lock:
            try:
                self._db.execute("BEGIN IMMEDIATE")
            except sqlite3.OperationalError as e:  # another process held it past the timeout
                raise AnswerError(f"the answer database is busy ({e}); try again",
                                  status=503) from None
            try:
                yield self._db
            except sqlite3.IntegrityError as e:  # the primary key, should a check be missed
                self._db.execute("ROLLBACK")
                raise AnswerError(f"already stored ({e}); nothing changed", status=409) from None
            except BaseException:
                self._db.execute("ROLLBACK")
                raise
            self._db.execute("COMMIT")

    def _row(self, pid: str, qid: str) -> dict | None:
        r = self._db.execute(f"SELECT {', '.join(_COLUMNS)} FROM answers WHERE participant=? "
                             "AND query_id=?", (pid, qid)).fetchone()
        return dict(zip(_COLUMNS, r)) if r else None

    # --- participants ---------------------------------------------------------------------
    def enroll(self, pids: list[str], new_key: bool = False) -> dict[str, str]:
        """Enrolls ``pids``; an enrolled one keeps its key unless ``new_key`` (then the old
        link stops working; answers are kept). Returns every enrolled participant's key."""
        for pid in pids:
            check_participant(pid)
        with self._write() as db:
            conflict = "DO UPDATE SET key=excluded.key" if new_key else "DO NOTHING"
            for pid in pids:
                db.execute("INSERT INTO participants VALUES (?, ?, ?) ON CONFLICT (participant) "
                           + conflict, (pid, make_key(), time.time()))
        return self.keys()

    def keys(self) -> dict[str, str]:
        """Participant -> key, in order of enrolment."""
        with self._lock:
            return dict(self._db.execute(
                "SELECT participant, key FROM participants ORDER BY rowid"))

    def check_key(self, pid: str, key) -> None:
        """403 unless ``pid`` is enrolled and ``key`` is its key (a constant-time compare)."""
        check_participant(pid)
        with self._lock:
            row = self._db.execute("SELECT key FROM participants WHERE participant=?",
                                   (pid,)).fetchone()
        given = key if isinstance(key, str) and _KEY.fullmatch(key) else ""
        match = hmac.compare_digest((row[0] if row else _NO_KEY).encode(), given.encode())
        if not (match and row):
            raise AnswerError(f"participant {pid!r}: not enrolled, or the key does not match "
                              "(open the link the study organiser gave you)", status=403)

    # --- checks ---------------------------------------------------------------------------
    def _check_query(self, qid: str) -> None:
        check_string("query_id", qid)
        if qid not in self._known:
            raise AnswerError(f"unknown query id {qid!r}", status=404)

    @staticmethod
    def _check_choice(choice: str) -> None:
        if not isinstance(choice, str) or choice not in CHOICES:
            raise AnswerError(f"choice {choice!r}: allowed: {', '.join(CHOICES)}")

    @staticmethod
    def _check_text(text: str | None) -> str:
        text = check_string("text", "" if text is None else text)
        if len(text) > MAX_TEXT:
            raise AnswerError(f"text: {len(text)} characters; at most {MAX_TEXT}", status=413)
        return text.strip()

    @staticmethod
    def _answered(pid: str, qid: str, row: dict) -> AnswerError:
        return AnswerError(f"query {qid!r} is already answered by {pid!r} (choice "
                           f"{row['choice']}); an answer is never changed", status=409)

    # --- writes ---------------------------------------------------------------------------
    def choose(self, pid: str, qid: str, choice: str) -> dict:
        """Records the choice; a different choice replaces an unexplained one (the participant
        went back); on a finished query only the same choice is accepted (a repeated click).
        Returns the stored row."""
        check_participant(pid)
        self._check_query(qid)
        self._check_choice(choice)
        with self._write() as db:
            row = self._row(pid, qid)
            if row and row["choice"] == choice:
                return row
            if row and row["done"]:
                raise self._answered(pid, qid, row)
            now = time.time()
            done = choice == "none"
            db.execute("DELETE FROM answers WHERE participant=? AND query_id=? AND done=0",
                       (pid, qid))
            db.execute("INSERT INTO answers VALUES (?, ?, ?, NULL, ?, ?, ?)",
                       (pid, qid, choice, int(done), now, now if done else None))
            return self._row(pid, qid)

    def explain(self, pid: str, qid: str, choice: str, text: str | None) -> dict:
        """Records the text (may be empty) written for ``choice`` and closes the query.

        409 if ``choice`` is not the stored choice (it changed in another tab since the text
        page was shown) or the query is finished with another text. Returns the stored row.
        """
        check_participant(pid)
        self._check_query(qid)
        if not isinstance(choice, str) or choice not in ("A", "B"):
            raise AnswerError(f"choice {choice!r}: the choice the text explains, A or B")
        text = self._check_text(text)
        with self._write() as db:
            row = self._row(pid, qid)
            if row is None:
                raise AnswerError(f"query {qid!r}: choose A, B or none first", status=409)
            if row["choice"] != choice:
                raise AnswerError(f"query {qid!r}: the text explains {choice}, but the stored "
                                  f"choice is {row['choice']} (changed in another tab?); "
                                  "nothing stored", status=409)
            if row["done"]:
                if (row["text"] or "") == text:
                    return row
                raise self._answered(pid, qid, row)
            db.execute("UPDATE answers SET text=?, done=1, done_at=? WHERE participant=? AND "
                       "query_id=? AND done=0", (text, time.time(), pid, qid))
            return self._row(pid, qid)

    def answer(self, pid: str, qid: str, choice: str, text: str | None = None
               ) -> tuple[dict, bool]:
        """Choice and text in one step (the JSON API); all checks before anything is stored.

        Returns (the stored row, whether it was stored before: the same answer sent again).
        """
        check_participant(pid)
        self._check_query(qid)
        self._check_choice(choice)
        text = self._check_text(text)
        if choice == "none" and text:
            raise AnswerError("text: give none with a choice of 'none' (no video was preferred)")
        with self._write() as db:
            row = self._row(pid, qid)
            if row and row["done"]:
                if row["choice"] == choice and (row["text"] or "") == text:
                    return row, True
                raise self._answered(pid, qid, row)
            now = time.time()
            chosen_at = row["chosen_at"] if row and row["choice"] == choice else now
            db.execute("DELETE FROM answers WHERE participant=? AND query_id=? AND done=0",
                       (pid, qid))
            db.execute("INSERT INTO answers VALUES (?, ?, ?, ?, 1, ?, ?)",
                       (pid, qid, choice, None if choice == "none" else text, chosen_at, now))
            return self._row(pid, qid), False

    # --- reads ----------------------------------------------------------------------------
    def position(self, pid: str) -> tuple[int, str | None, str | None]:
        """(queries done, the next query id or None when finished, its pending choice or None)."""
        check_participant(pid)
        with self._lock:
            rows = dict((q, (c, d)) for q, c, d in self._db.execute(
                "SELECT query_id, choice, done FROM answers WHERE participant=?", (pid,)))
        done = sum(1 for q in self.query_ids if rows.get(q, (None, 0))[1])
        for q in self.query_ids:
            c, d = rows.get(q, (None, 0))
            if not d:
                return done, q, c
        return done, None, None

    def rows(self, pid: str | None = None) -> list[dict]:
        with self._lock:
            return _select(self._db, pid)


def _select(db: sqlite3.Connection, pid: str | None = None) -> list[dict]:
    sql = f"SELECT {', '.join(_COLUMNS)} FROM answers"
    args: tuple = ()
    if pid is not None:
        sql, args = sql + " WHERE participant=?", (pid,)
    return [dict(zip(_COLUMNS, r)) for r in db.execute(sql + " ORDER BY participant, chosen_at",
                                                      args)]


def read_rows(path: str | Path) -> list[dict]:
    """All rows of an answer database (no query list needed; nothing written).

    Opened by path, so any file name opens exactly that file; ``query_only`` refuses writes
    (a read-only open would leave ``-wal`` / ``-shm`` files behind).
    """
    path = Path(path)
    if not path.is_file():
        raise AnswerError(f"{path}: no such answer database", status=404)
    db = sqlite3.connect(path, timeout=10)
    try:
        db.execute("PRAGMA query_only=1")
        return _select(db)
    except sqlite3.DatabaseError as e:
        raise AnswerError(f"{path}: not an answer database ({e})") from None
    finally:
        db.close()


def enroll(path: str | Path, pids: list[str], new_key: bool = False) -> dict[str, str]:
    """Enrolls ``pids`` in the answer database at ``path`` (see ``AnswerStore.enroll``)."""
    store = AnswerStore(path, [])
    try:
        return store.enroll(pids, new_key=new_key)
    finally:
        store.close()


def participant_keys(path: str | Path) -> dict[str, str]:
    """Participant -> key of an existing answer database."""
    if not Path(path).is_file():
        raise AnswerError(f"{path}: no such answer database", status=404)
    store = AnswerStore(path, [])
    try:
        return store.keys()
    finally:
        store.close()
