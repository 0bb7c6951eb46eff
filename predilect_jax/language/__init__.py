"""Language layer: explanations in free text -> (feature, sentiment, value) triples.
``explain(text, task, backend)`` returns triples and diagnostics from any backend (``offline``
rules, an OpenAI-compatible server, either behind a disk cache); ``to_explanation`` turns
triples into the arrays the training program reads. It owns every word: the 2,000-character cap
on a text, wherever it enters (``limits``); task vocabularies, name resolution, vocabulary
files, the parser, the prompt (``registry``, ``tasks``, ``declared``, ``cues``, ``vocab``,
``parse``, ``prompt``); the offline rules and their readings of a clause: statements and a
feature named in it, whether it is about the chosen option or the other, which video it names by
label and which was chosen (``offline``, ``text``, ``mentions``, ``subjects``, ``referents``);
the LLM client (``backend``, ``backends``); the answer cache of any backend: SHA-256 keys,
content digests, entries it cannot trust set aside (``cache``); llm-eval's scoring
(``evaluate``).

May import: ``MAY_IMPORT``: the settings only; never the envs or training code.
"""

MAY_IMPORT = ("config",)
