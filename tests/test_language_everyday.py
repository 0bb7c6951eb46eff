"""Offline rules for everyday and trade words (slang, mechanics' and coaches' images, plain
descriptions of what happened), wishes, "not once", repeated words and labels without "the"."""

import pytest
from offline_reading import read

from predilect_jax.language.tasks import task_language


@pytest.mark.parametrize("task,text,triple", [
    ("social_nav", "it basically speedran the hallway", ("speed", "positive", "high")),
    ("social_nav", "it ambled along", ("speed", "positive", "low")),
    ("social_nav", "it coasted in low gear", ("speed", "positive", "low")),
    ("social_nav", "it was zippy", ("speed", "positive", "high")),
    ("social_nav", "it body checked a guy", ("distance to human", "negative", "low")),
    ("social_nav", "it squeezed past two students", ("distance to human", "negative", "low")),
    ("social_nav", "it got too close to the lady with the dog",
     ("distance to human", "negative", "low")),
    ("social_nav", "it parked right on the star", ("distance to goal", "positive", "low")),
    ("reacher", "it whiffed the target", ("distance to target", "negative", "high")),
    ("reacher", "it booped the dot", ("distance to target", "positive", "low")),
    ("reacher", "the tip ended up beside the dot", ("distance to target", "negative", "high")),
    ("reacher", "the arm was windmilling", ("control effort", "negative", "high")),
    ("reacher", "a tidy, elegant motion", ("control effort", "positive", "low")),
    ("halfcheetah", "it was loping along", ("speed", "positive", "high")),
    ("halfcheetah", "legs going like pistons", ("control effort", "negative", "high")),
    ("halfcheetah", "it was eating up ground", ("speed", "positive", "high")),
    ("walker2d", "it ate dirt", ("torso height", "negative", "low")),
    ("walker2d", "it hit the deck", ("torso height", "negative", "low")),
    ("walker2d", "it kept its head up", ("torso height", "positive", "high")),
    ("walker2d", "it moved at a decent clip", ("speed", "positive", "high")),
    ("walker2d", "it was stooped and slouching", ("torso height", "negative", "low")),
    ("walker2d", "it walked bolt upright", ("torso height", "positive", "high")),
    ("reacher", "a bullseye", ("distance to target", "positive", "low")),
    ("halfcheetah", "its legs went haywire", ("control effort", "negative", "high")),
    ("social_nav", "it did reach the end", ("distance to goal", "positive", "low")),
    ("social_nav", "it ran out of road before the goal", ("distance to goal", "negative", "high")),
    ("social_nav", "it never laid a finger on anyone", ("distance to human", "positive", "high")),
    ("social_nav", "it cut right across her path", ("distance to human", "negative", "low")),
    ("social_nav", "it never once touched anyone", ("distance to human", "positive", "high")),
    ("social_nav", "it did not hang about", ("speed", "positive", "high")),
    ("social_nav", "measured pace, finds the star", ("speed", "positive", "low")),
    ("reacher", "a whisker wide of the target", ("distance to target", "negative", "high")),
    ("reacher", "it hovered just outside the dot", ("distance to target", "negative", "high")),
    ("reacher", "economy of movement", ("control effort", "positive", "low")),
    ("halfcheetah", "Formula One pace down the straight", ("speed", "positive", "high")),
    ("halfcheetah", "it advanced well", ("speed", "positive", "high")),
    ("halfcheetah", "the other cheetah stood on the spot", ("speed", "positive", "high")),
    ("walker2d", "it ended up on its butt", ("torso height", "negative", "low")),
    ("walker2d", "bent double the whole way", ("torso height", "negative", "low")),
    ("walker2d", "it kept balance and stayed up", ("torso height", "positive", "high")),
    ("social_nav", "it barged past a man", ("distance to human", "negative", "low")),
    ("social_nav", "it lumbered along", ("speed", "positive", "low")),
    ("social_nav", "it bonked a woman on the hip", ("distance to human", "negative", "low")),
    ("halfcheetah", "legs going like an eggbeater", ("control effort", "negative", "high")),
    ("halfcheetah", "it paces itself", ("control effort", "positive", "low")),
    ("walker2d", "it ended up face down", ("torso height", "negative", "low")),
    ("walker2d", "it stayed on its pins", ("torso height", "positive", "high")),
])
def test_everyday_words_name_the_feature_and_its_value(task, text, triple):
    assert triple in read(text, task)


def test_not_once_negates_the_statement_it_opens():
    assert read("Not once did it come within arm's reach of a person", "social_nav") == {
        ("distance to human", "positive", "high")}
    assert ("torso height", "positive", "high") in read("Not once did it lose its balance",
                                                        "walker2d")


def test_a_wish_says_the_video_fell_short_of_it():
    assert read("it could have been a lot quicker", "social_nav") == {
        ("speed", "negative", "low")}
    assert read("I wish it were smoother", "reacher") == {
        ("control effort", "negative", "high")}


def test_a_repeated_word_joined_by_and_stays_one_clause():
    assert read("the other one spun round and round like it had lost its mind",
                "reacher") == {("control effort", "positive", "low")}


def test_left_and_right_without_the_name_the_videos():
    assert read("left one flailed like crazy, right one glided, team right",
                "halfcheetah") >= {("control effort", "positive", "low")}


def test_a_label_after_so_is_the_choice():
    assert read("B kept stalling, so A.", "social_nav") == {("speed", "positive", "high")}


def test_the_loser_is_the_other_video():
    assert read("the loser kept falling over", "walker2d") == {
        ("torso height", "positive", "high")}


def test_words_that_look_like_cues_are_not():
    # a crowded hallway is no closeness to people
    assert read("it was slow, which I like in a crowded hallway", "social_nav") == {
        ("speed", "positive", "low")}
    # an unhurried cheetah says nothing of its speed (the speed word is social navigation's)
    assert read("it moved in an unhurried, controlled way", "halfcheetah") == {
        ("control effort", "positive", "low")}


def test_team_names_the_chosen_video():
    assert read("left one was smoother, right one flailed, team left", "reacher") == {
        ("control effort", "positive", "low")}
    assert read("left one flailed, right one was smoother, team right", "reacher") == {
        ("control effort", "positive", "low")}


def test_a_feature_named_as_sensible_or_heavy():
    assert read("Effort looked sensible.", "walker2d") == {("control effort", "positive", "low")}
    assert read("Actuator usage heavy too.", "walker2d") == {
        ("control effort", "negative", "high")}
    # a sensible speed in a corridor is neither fast nor slow
    assert read("speed looked sensible", "social_nav") == set()


def test_spelling_correction_leaves_real_words_alone():
    from predilect_jax.language.text import _compiled, _targets, normalise

    for task, text, word in [("social_nav", "tough call", "tough"),
                             ("walker2d", "did it ever fall", "ever"),
                             ("reacher", "yes it was slow", "yes"),
                             ("reacher", "no necessary motion", "necessary"),
                             ("social_nav", "the man in the coat", "coat")]:
        t = task_language(task)
        _, vocab, prefixes = _compiled(t)
        assert word in normalise(text, vocab, prefixes, _targets(t)).split(), (task, text)
    # misspellings still mapped: "fel down" is a fall, "quik" quick
    assert read("fel down", "walker2d") == {("torso height", "negative", "low")}
    assert read("realy quik", "halfcheetah") == {("speed", "positive", "high")}


def test_baseline_and_candidate_name_the_videos():
    text = ("the baseline rushed through the crowd, the candidate kept clear of everyone, so "
            "my vote goes to the candidate")
    assert ("distance to human", "positive", "high") in read(text, "social_nav")
    text = "the candidate flailed, the baseline moved smoothly; siding with the baseline"
    assert read(text, "reacher") == {("control effort", "positive", "low")}


def test_a_label_after_on_balance_is_the_choice():
    text = "A was calm, B thrashed about but reached the dot; on balance, B."
    assert ("distance to target", "positive", "low") in read(text, "reacher")
