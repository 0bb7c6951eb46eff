"""Offline rules for whom a clause is about (``language.subjects``) and for the words around a
cue that change what it says: a trailing "the other one", a "which" after the other option, a
bare "other", "at least" against "the least", "a good inch" as a measure, a verdict weighed by
"but", nouns that look like cues ("the whole race", "out of the stalls")."""

import pytest
from offline_reading import read

from predilect_jax.language.subjects import about_other


@pytest.mark.parametrize("clause,about", [
    ("the other one hit people", True),
    ("because other was flailing everywhere", True),
    ("the other bot kept bumping people", True),
    ("it was faster than the other one", False),
    ("more quick than other one", None),
    ("it went straight to the dot", False),
    ("went straight to the dot", None),
    ("it was wobbling like it was on skates for the first time", False),
    ("the first one fell over", True),
    ("the one i did not pick was wiggling its legs", True),
    ("it moved briskly without all the kicking the other one did", False),
])
def test_about_other(clause, about):
    assert about_other(clause) is about


def test_a_trailing_other_one_names_the_subject_before_it():
    text = "spinning like a fairground ride, the other one. this one just touched the spot"
    assert read(text, "reacher") == {("distance to target", "positive", "low"),
                                     ("control effort", "positive", "low")}
    text = "So slow that people walk around it. That's the other video."
    assert read(text, "social_nav") == {("speed", "positive", "high")}
    # without the trailing name the same words are about the chosen one
    assert read("spinning like a fairground ride", "reacher") == {
        ("control effort", "negative", "high")}


def test_which_after_the_other_is_about_the_other():
    text = "it got a bit close to a man. Still better than the other, which didn't finish."
    assert ("distance to goal", "positive", "low") in read(text, "social_nav")
    assert read("Still better than other which not moved at all.", "walker2d") == {
        ("speed", "positive", "high")}
    # the praise of the comparison is not carried over to the other option
    text = "still better than the other one which was phasing thru humans"
    assert read(text, "social_nav") == {("distance to human", "positive", "high")}


def test_at_least_is_no_inverter_but_the_least_is():
    assert read("at least it went forward", "halfcheetah") == {("speed", "positive", "high")}
    assert read("the least jittery of the two", "reacher") == {
        ("control effort", "positive", "low")}
    assert read("the most jittery of the two", "reacher") == {
        ("control effort", "negative", "high")}


def test_a_good_measure_is_no_praise():
    assert read("it stopped a good inch short of the target", "reacher") == {
        ("distance to target", "negative", "high")}
    assert read("a good few yards shy of the star", "social_nav") == {
        ("distance to goal", "negative", "high")}
    assert read("it got there though it thrashed about a great deal", "reacher") == {
        ("distance to target", "positive", "low"), ("control effort", "negative", "high")}
    assert read("it was a good reach, right on the dot", "reacher") == {
        ("distance to target", "positive", "low")}


def test_a_verdict_weighed_by_but_judges_nothing_before_it():
    text = "Ended right on top of the star and didn't bother anyone. Boring but correct."
    assert read(text, "social_nav") == {("distance to goal", "positive", "low"),
                                        ("distance to human", "positive", "high")}
    # a verdict standing alone still judges the clause before it
    assert read("It crouched the whole time. Weird.", "walker2d") == {
        ("torso height", "negative", "low")}


def test_nouns_that_look_like_cues():
    assert read("Stayed on its feet the whole race.", "walker2d") == {
        ("torso height", "positive", "high")}
    assert read("bolted out of the stalls", "halfcheetah") == {("speed", "positive", "high")}
    assert read("smooth running, not much kicking", "halfcheetah") == {
        ("control effort", "positive", "low")}
    assert read("didnt reach the star, ran out of time", "social_nav") == {
        ("distance to goal", "negative", "high")}
    assert read("Both are equally bad, flipped a coin", "halfcheetah") == set()
    assert read("Both videos froze on my end.", "walker2d") == set()


def test_wishes_and_the_contracted_id():
    assert read("Id still want it a bit slower round corners", "social_nav") == {
        ("speed", "negative", "high")}
    assert read("I liked that it didn't waste effort, though I wish it had gone faster.",
                "halfcheetah") == {("control effort", "positive", "low"),
                                   ("speed", "negative", "low")}


def test_an_emoji_ends_a_clause():
    text = "it actually stayed on its feet 🧍 the other one faceplanted instantly"
    assert read(text, "walker2d") == {("torso height", "positive", "high")}


def test_a_relative_clause_does_not_name_the_subject():
    text = "it was rather wild, but it did get its finger to the target which the other one " \
           "never managed"
    assert ("distance to target", "positive", "low") in read(text, "reacher")
    assert about_other("it got to the dot which the other one never managed") is False
    # "which I did not love" judges the fact before it, not the other option
    text = "It's slower than the other, which I didn't love, but it never cuts across anyone."
    assert ("distance to human", "positive", "high") in read(text, "social_nav")


def test_what_a_choice_is_preferred_over_is_the_other_options():
    text = "I'll take that over the near-collision the other one had"
    assert read(text, "social_nav") == {("distance to human", "positive", "high")}


def test_knees_are_body_parts_unless_it_is_on_them():
    assert read("heavy steps, a lot of wasted effort in the hips and knees", "walker2d") == {
        ("control effort", "negative", "high")}
    assert read("it ended on its knees", "walker2d") == {("torso height", "negative", "low")}
    assert ("torso height", "negative", "low") in read("it did the knee-walk", "walker2d")


@pytest.mark.parametrize("task,text,triple", [
    ("social_nav", "the other ploughed into someone", ("distance to human", "positive", "high")),
    ("social_nav", "it glides the last few metres onto its mark",
     ("distance to goal", "positive", "low")),
    ("social_nav", "no lurches, no sudden sprints", ("speed", "positive", "low")),
    ("reacher", "it decelerates and comes to rest on the target",
     ("distance to target", "positive", "low")),
    ("reacher", "Pin-point.", ("distance to target", "positive", "low")),
    ("reacher", "neither arm gets there", ("distance to target", "negative", "high")),
    ("reacher", "it didn't wear itself out", ("control effort", "positive", "low")),
    ("halfcheetah", "the effort looks enormous", ("control effort", "negative", "high")),
    ("halfcheetah", "the one that looked less busy with its legs",
     ("control effort", "positive", "low")),
    ("walker2d", "the other one kneels down and gives up", ("speed", "positive", "high")),
    ("walker2d", "it really covers ground", ("speed", "positive", "high")),
    ("walker2d", "it used like max power the whole time", ("control effort", "negative", "high")),
])
def test_movement_and_everyday_words(task, text, triple):
    assert triple in read(text, task)


def test_careful_alone_is_a_manner_and_around_people_a_distance():
    assert read("I like slow and careful.", "social_nav") == {("speed", "positive", "low")}
    assert read("it was careful around the crowd", "social_nav") == {
        ("distance to human", "positive", "high")}
    assert read("cautious near the family", "social_nav") == {
        ("distance to human", "positive", "high")}


def test_what_is_compared_with_the_one_that_did_something_is_the_others():
    text = "it dragged itself along, but it got further than the one that stood still"
    assert ("speed", "positive", "high") in read(text, "walker2d")
    text = "covered more ground than the one that just stood there"
    assert read(text, "walker2d") == {("speed", "positive", "high")}


def test_what_is_denied_of_the_other_is_said_of_this_one():
    text = "It moved at a brisk pace without all the kicking the other one did."
    assert read(text, "walker2d") == {("speed", "positive", "high"),
                                      ("control effort", "positive", "low")}


def test_a_trailing_unlike_the_other_is_a_comparison():
    assert ("torso height", "positive", "high") in read(
        "flapped about a bit, but it stayed upright unlike the other.", "walker2d")


def test_rather_this_than_that_negates_that():
    text = "A little slow, but I'd rather that than it falling over like the other."
    assert ("torso height", "positive", "high") in read(text, "walker2d")


def test_a_contrast_without_a_subject_keeps_the_one_before():
    text = "the other one was faster but kept falling over, so we chose this one"
    assert ("torso height", "positive", "high") in read(text, "walker2d")
    # with a subject of its own it is about the chosen one
    assert ("torso height", "negative", "low") in read(
        "the other one was faster but this one fell over", "walker2d")


def test_negated_judgement_of_a_named_feature():
    assert ("speed", "negative", "low") in read(
        "I preferred how calm the stride was. Speed wasn't great tbh.", "halfcheetah")
    assert read("low drama, low battery drain, stays upright", "walker2d") >= {
        ("control effort", "positive", "low")}


def test_neither_reached_it_but_this_one_got_closer():
    assert read("Neither got to the star but this one got closer.", "social_nav") == {
        ("distance to goal", "positive", "low")}


def test_straight_away_is_no_posture():
    assert read("The other one fell flat on its face straight away", "walker2d") == {
        ("torso height", "positive", "high")}
    assert read("it walked tall and straight", "walker2d") == {
        ("torso height", "positive", "high")}


def test_a_doubt_whether_it_happened_is_no_statement():
    assert read("I think this one used less energy, though I'm not sure either of them hit "
                "the dot.", "reacher") == {("control effort", "positive", "low")}
    # a hedged judgement is still read as a statement of its feature
    assert "control effort" in {f for f, _, _ in read(
        "Galloped along. I'm not sure it needed to kick quite that hard, though.", "halfcheetah")}


def test_a_steady_pace_and_a_buffer():
    assert read("Nice and steady pace, kept its distance from the people.", "social_nav") == {
        ("speed", "positive", "low"), ("distance to human", "positive", "high")}
    assert ("distance to human", "positive", "high") in read(
        "this one kept a proper buffer around pedestrians", "social_nav")


def test_technical_prose():
    text = "Quicker to the goal than the alternative, though it passed closer to the " \
           "pedestrians than I'd like."
    assert read(text, "social_nav") >= {("distance to human", "negative", "low")}
    assert ("distance to human", "negative", "low") in read(
        "Goal attained. Clearance to people was marginal.", "social_nav")
    assert read("Greater horizontal displacement per stride.", "halfcheetah") == {
        ("speed", "positive", "high")}
    assert read("Final error is worse than I'd accept.", "reacher") == {
        ("distance to target", "negative", "high")}
    text = "It made good forward progress without the frantic pedalling of the rejected clip."
    assert read(text, "halfcheetah") == {("speed", "positive", "high"),
                                         ("control effort", "positive", "low")}
    assert ("control effort", "negative", "high") in read(
        "I would not call its motion efficient either", "halfcheetah")


def test_what_it_did_before_settling_gives_way_to_where_it_settled():
    assert read("Overshot the target a couple of times before settling on it.", "reacher") == {
        ("distance to target", "positive", "low")}
    # "before the goal" is a place, not a later state
    assert ("distance to goal", "negative", "high") in read(
        "rushed it and ran out of road before the goal", "social_nav")
