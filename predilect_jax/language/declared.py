"""The language of an env of one's own (``config.external``), from what its class or
``register_env`` declares once: per feature its words (``synonyms``, ``high``, ``low``,
``units``) and the task's ``description``.

A feature without words is read by its name and its head word: ``gripper_force`` is called
"gripper force" (also "gripper_force" and "force", the last word, unless another feature's
name ends in it too), so the offline rules find it where a text names it ("the gripper force
was too high", "too much force") and miss what only paraphrases it ("it pushed too hard");
docs/your-own-env.md measures which sentences it gets right.
"""

from __future__ import annotations

from predilect_jax.config import ConfigError
from predilect_jax.language.registry import LanguageFeature, TaskLanguage

_GENERIC = frozenset("x y z the of a an to is".split())


def spoken(feature: str) -> str:
    """A feature column's name as words: ``gripper_force`` -> "gripper force"."""
    return " ".join(w for w in feature.replace("-", "_").split("_") if w)


def language_of(task: str, features: tuple[str, ...], directions: tuple[int, ...],
                words: dict[str, dict], description: str | None, cls_name: str) -> TaskLanguage:
    """The ``TaskLanguage`` of an env of one's own (``glossary`` on: the prompt lists each
    feature's units and words)."""
    heads = [spoken(f).split()[-1] for f in features]
    feats = []
    for f, d, head in zip(features, directions, heads):
        w = words.get(f, {})
        name = spoken(f)
        own = [head] if (heads.count(head) == 1 and head != name and len(head) > 2
                         and head not in _GENERIC) else []
        synonyms = tuple(dict.fromkeys(x for x in (*w.get("synonyms", ()), f, *own)
                                       if x != name))
        feats.append(LanguageFeature(name, f, d, synonyms=synonyms,
                                     high=tuple(w.get("high", ())), low=tuple(w.get("low", ())),
                                     units=" ".join(w.get("units", ()))))
    context = description or (f"You are a robot ({cls_name}) whose behaviour in two videos "
                               "the user compared.")
    return TaskLanguage(task=task, context=context, features=tuple(feats), glossary=True)


def declared_by_env(task: str) -> TaskLanguage | None:
    """The language of env ``task`` if it comes from outside the package (a spec, an entry
    point, a registered one); None if no env of that name exists. KeyError (one line) where its
    module does not import or its declaration is bad."""
    from predilect_jax.config import ENVS, env_facts, is_external
    from predilect_jax.config.external import entry_points, is_spec

    if not (task in ENVS or is_spec(task) or task in entry_points()) or not is_external(task):
        return None
    try:
        facts = env_facts(task)
    except ConfigError as e:
        raise KeyError(str(e)) from None
    return language_of(task, facts.features, facts.directions, dict(facts.words),
                       facts.description, facts.cls)
