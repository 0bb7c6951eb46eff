"""How long one explanation may be, wherever a text enters: the study form (``feedback``),
``predilect explain``, ``predilect llm-eval`` and every backend's ``explain``.

An explanation is a sentence or a few; 2,000 characters holds about 300 words. The cap bounds
the offline rules' time on any text (docs/reliability.md): they compare the statements of a
text with each other, so their time grows faster than the text's length.
"""

from __future__ import annotations

MAX_TEXT_CHARS = 2000


def too_long(text: str) -> str | None:
    """None if ``text`` is within the cap, else why it is refused (one line)."""
    if len(text) <= MAX_TEXT_CHARS:
        return None
    return (f"text of {len(text):,} characters; at most {MAX_TEXT_CHARS:,} (an explanation "
            "is a sentence or a few)")
