"""Language layer: explanations in free text -> (feature, sentiment, value) triples.

``explain(text, task, backend)`` returns triples and diagnostics from any backend (``offline``
rules, an OpenAI-compatible server, either behind a disk cache); ``to_explanation`` turns triples
into the arrays the training program reads.
"""
