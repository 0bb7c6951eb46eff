"""The paper's prompt (section 4.1), built from the task context, its features and the text."""

from __future__ import annotations

from predilect_jax.language.registry import TaskLanguage


def build_prompt(text: str, task: TaskLanguage) -> str:
    """The prompt of the paper's example, with this task's context and feature list."""
    features = ", ".join(task.names)
    return (
        f"{task.context} The user had to pick between two alternatives and picked their "
        "preferred alternative and they are now giving an explanation for their pick. Which "
        f"feature(s) was most important of [{features}]? The text given by the user is: "
        f"'{text}' Please respond in the following format for each feature that is relevant to "
        "the text given by the user: [feature:insert feature, sentiment:insert positive or "
        "negative, value: insert high or low]. Sentiment explains if the user thought the robot "
        "was behaving well in regards to the feature, if the robot behaved well it should be "
        "positive, else negative. Value indicates if the value of the feature was high or low. "
        "Only mention the features that are relevant, disregard the others."
    ) + (f" {glossary(task)}" if task.glossary else "")


def glossary(task: TaskLanguage) -> str:
    """One sentence per feature with its units and words: "About gripper force: in N; also
    called grip; high means pushed too hard; low means gentle." ("" for a feature with none)."""
    out = []
    for f in task.features:
        parts = [f"in {f.units}"] if f.units else []
        others = [w for w in f.synonyms if w != f.name]
        if others:
            parts.append("also called " + ", ".join(others))
        for side, words in (("high", f.high), ("low", f.low)):
            if words:
                parts.append(f"{side} means " + ", ".join(w.replace("*", "...") for w in words))
        if parts:
            out.append(f"About {f.name}: " + "; ".join(parts) + ".")
    return " ".join(out)
