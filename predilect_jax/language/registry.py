"""Language features of each task: what the model is shown, and what the offline rules read.

``language.tasks`` declares each task's ``TaskLanguage``; ``tasks.task_language(name)`` returns it,
with a vocabulary file's words (``language.vocab``) where one is loaded. Each
``LanguageFeature`` names the env feature (a column of the per-step feature tensor) it stands
for; envs know nothing of language.
"""

from __future__ import annotations

import dataclasses


@dataclasses.dataclass(frozen=True)
class LanguageFeature:
    """One feature as language sees it.

    Attributes:
      name: as shown to the model and written in triples, e.g. "distance to human".
      feature: the env feature (``env.feature_names``) it maps to.
      direction: +1 higher is better, -1 lower is better, 0 no fixed direction.
      synonyms: other names a model or a person may use for the feature ("human distance").
      aliases: further names of the quantity that a feature list (a data set, ``--features``)
        may use, e.g. "x-axis velocity"; they resolve names (``TaskLanguage.resolve``) but are
        not read in explanations, where they would be too loose.
      high: phrases saying the metric was high ("far from people", "fast").
      low: phrases saying it was low ("hit someone", "slow").
      (Phrases are lower case words; ``*`` ends a prefix: "collid*" matches "collided".)
    """

    name: str
    feature: str
    direction: int
    synonyms: tuple[str, ...] = ()
    high: tuple[str, ...] = ()
    low: tuple[str, ...] = ()
    aliases: tuple[str, ...] = ()
    units: str = ""  # e.g. "N", "m/s"; shown in the prompt of a task with a glossary

    @property
    def accepted(self) -> tuple[str, ...]:
        """Every name ``TaskLanguage.resolve`` matches exactly (after normalisation)."""
        return tuple(dict.fromkeys((self.name, *self.synonyms, *self.aliases)))


@dataclasses.dataclass(frozen=True)
class TaskLanguage:
    """task: env name; context: the task description that opens the prompt; glossary: the
    prompt also lists each feature's units and words (``prompt.glossary``), as for an env of
    one's own, whose names a model has not seen before (``language.declared``)."""

    task: str
    context: str
    features: tuple[LanguageFeature, ...]
    glossary: bool = False

    @property
    def names(self) -> list[str]:
        return [f.name for f in self.features]

    def feature(self, name: str) -> LanguageFeature:
        for f in self.features:
            if f.name == name:
                return f
        raise KeyError(name)

    def resolve(self, name: str) -> LanguageFeature:
        """The feature that ``name`` (a caller's name for it) stands for.

        Names are compared after normalisation (case, punctuation, hyphens, plurals, word
        order, filler words such as "the", "of", "between"): first exactly against each
        feature's name, synonyms and aliases; else by the words they share, each word weighted
        by how few of the task's features use it, so "distance between the fingers and the
        goal" is Reacher's distance to target and a bare "distance" in social navigation (goal
        or human?) is ambiguous. ``KeyError`` with one line naming ``name`` and listing the
        features with their accepted names when nothing, or more than one feature, fits.
        """
        given = _tokens(name) if isinstance(name, str) else frozenset()
        if not given:
            raise KeyError(f"feature {name!r}: not a name of one of {self.task}'s features; "
                           f"{self._accepted_list()}")
        for f in self.features:
            if any(_tokens(a) == given for a in f.accepted):
                return f
        users: dict[str, set[str]] = {}
        for f in self.features:
            for a in f.accepted:
                for t in _tokens(a):
                    users.setdefault(t, set()).add(f.name)
        score = {f.name: sum(1.0 / len(users[t]) for t in given
                             if f.name in users.get(t, ()))
                 for f in self.features}
        ranked = sorted(score.items(), key=lambda kv: -kv[1])
        best = ranked[0]
        if best[1] >= 1.0 and (len(ranked) == 1 or best[1] > ranked[1][1]):
            return self.feature(best[0])
        if best[1] > 0 and len(ranked) > 1 and best[1] == ranked[1][1]:
            tied = [n for n, v in ranked if v == best[1]]
            raise KeyError(f"feature {name!r} is ambiguous in {self.task} (it could be "
                           f"{' or '.join(map(repr, tied))}); {self._accepted_list()}")
        raise KeyError(f"feature {name!r} matches none of {self.task}'s features; "
                       f"{self._accepted_list()}")

    def _accepted_list(self) -> str:
        return "features: " + "; ".join(f"{f.name!r} (also: {', '.join(f.accepted[1:])})"
                                        for f in self.features)

    def with_features(self, names: list[str] | None, context: str | None) -> TaskLanguage:
        """A copy restricted to ``names`` (in that order), each resolved (``resolve``) and
        renamed to the caller's name, so prompts show and answers come back under it; and/or
        with another context. ``KeyError`` for a name that fits no feature or two names of
        one feature."""
        feats = self.features
        if names:
            picked, owner = [], {}
            for n in names:
                f = self.resolve(n)
                if f.name in owner:
                    raise KeyError(f"features {owner[f.name]!r} and {n!r} both name "
                                   f"{self.task}'s {f.name!r}")
                owner[f.name] = n
                picked.append(f if n == f.name else dataclasses.replace(
                    f, name=n, synonyms=tuple(dict.fromkeys((f.name, *f.synonyms)))))
            feats = tuple(picked)
        return dataclasses.replace(self, features=feats, context=context or self.context)


_FILLER = frozenset("the of a an to from between and its it s robot robots agent in on at "
                    "for with by how much per step".split())


def _tokens(name: str) -> frozenset[str]:
    """The content words of a feature name: lower case, split at anything not a letter or
    digit, filler words dropped, plurals folded."""
    import re

    words = re.findall(r"[a-z0-9]+", name.lower())
    return frozenset(_singular(w) for w in words if w not in _FILLER)


def _singular(w: str) -> str:
    if len(w) > 3 and w.endswith("ies"):
        return w[:-3] + "y"
    if len(w) > 3 and w.endswith("s") and not w.endswith(("ss", "us", "is")):
        return w[:-1]
    return w
