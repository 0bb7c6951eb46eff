"""Offline rules for how explanations are written: videos named by label, pronouns, contrast,
clause endings, spelling, bare names and the reason for a choice."""

import pytest
from offline_reading import read

from predilect_jax.language.tasks import task_language


# --- videos named by label ------------------------------------------------------------------

@pytest.mark.parametrize("text", [
    "The left cheetah sprinted ahead, while the right one hopped in place.",
    "The left cheetah hopped in place, while the right one sprinted ahead.",
    "The first clip's cheetah sprinted ahead; the second one hopped in place.",
])
def test_the_chosen_video_is_the_one_the_text_speaks_better_of(text):
    assert read(text, "halfcheetah") == {("speed", "positive", "high")}


def test_a_choice_verb_names_the_chosen_video():
    text = "I picked B since it waited for the crowd to pass, and A did the same."
    assert read(text, "social_nav") == {("distance to human", "positive", "high")}
    assert read("I preferred it to A, B waited for the crowd to pass",
                "social_nav") == {("distance to human", "positive", "high")}


def test_one_video_named_by_letter_keeps_a_as_the_chosen_one():
    assert read("A bumped into a man", "social_nav") == {("distance to human", "negative", "low")}


def test_a_relative_clause_is_about_the_label_before_it():
    text = "The second arm was calmer than the first, which shook the whole time."
    assert read(text, "reacher") == {("control effort", "positive", "low")}


# --- pronouns, contrast and clause endings --------------------------------------------------

def test_a_bare_it_continues_the_subject_of_its_sentence():
    assert read("The other one was quicker but it bumped a woman", "social_nav") == {
        ("distance to human", "positive", "high"), ("speed", "negative", "low")}


def test_across_a_contrast_the_later_statement_of_a_feature_stands():
    assert read("it tripped once but it never fell down", "walker2d") == {
        ("torso height", "positive", "high")}


def test_a_contrast_word_closing_a_sentence_contrasts_its_clause():
    assert read("it gave people room, a little slow though", "social_nav") == {
        ("distance to human", "positive", "high"), ("speed", "negative", "low")}


def test_a_short_evaluation_after_a_clause_judges_it():
    assert read("it rushed past everyone, hated that", "social_nav") >= {
        ("speed", "negative", "high")}


def test_a_hedged_evaluation_does_not_negate_the_clause_before():
    assert read("it got nearer to the dot, not perfect", "reacher") == {
        ("distance to target", "positive", "low")}


def test_well_before_a_degree_word_is_no_praise():
    assert read("it stopped well short of the star", "social_nav") == {
        ("distance to goal", "negative", "high")}


def test_a_choice_with_its_reason_makes_the_reason_positive():
    text = "It brushed past a man. Picked it anyway cause it was faster."
    assert ("speed", "positive", "high") in read(text, "social_nav")


def test_negation_reaches_a_named_feature_a_few_words_on():
    assert read("it did not seem to use much effort", "reacher") == {
        ("control effort", "positive", "low")}
    assert read("not the most efficient motion", "reacher") == {
        ("control effort", "negative", "high")}


def test_barely_made_progress_is_a_negation():
    assert read("it barely made progress", "walker2d") == {("speed", "negative", "low")}


# --- words ----------------------------------------------------------------------------------

def test_hyphenated_words_and_swapped_letters_are_read():
    assert read("the other one face-planted", "walker2d") == {("torso height", "positive", "high")}
    assert read("the otehr one collapsed", "walker2d") == {("torso height", "positive", "high")}


def test_an_arm_flailing_or_spinning_spends_effort():
    assert read("less flailing than the other arm", "reacher") == {
        ("control effort", "positive", "low")}
    assert read("it kept spinning", "reacher") == {("control effort", "negative", "high")}


def test_a_text_that_only_names_a_feature_gives_its_good_extreme():
    assert read("velocity, mainly", "halfcheetah") == {("speed", "positive", "high")}
    assert read("velocity, mainly", "social_nav") == set()  # no good direction


def test_a_feature_named_with_a_magnitude_is_not_read_by_the_cues_inside_it():
    assert read("smaller goal distance than the other", "social_nav") == {
        ("distance to goal", "positive", "low")}


def test_closeness_to_any_person_is_a_small_distance():
    assert read("it came near a pedestrian", "social_nav") == {
        ("distance to human", "negative", "low")}
    assert read("it never got close to anybody", "social_nav") == {
        ("distance to human", "positive", "high")}


def test_doubt_after_a_clause_does_not_negate_it():
    assert read("it got nearer to the star, but I am not sure", "social_nav") == {
        ("distance to goal", "positive", "low")}


def test_the_video_one_outran_is_compared_with_not_described():
    assert read("it outran the other one", "halfcheetah") == {("speed", "positive", "high")}


def test_rather_than_negates_what_follows():
    assert read("it moved like a calm hand rather than a flailing one", "reacher") == {
        ("control effort", "positive", "low")}


def test_metres_from_the_star_is_a_distance_left():
    assert read("it ended two metres from the star", "social_nav") == {
        ("distance to goal", "negative", "high")}


def test_a_stride_as_a_noun_says_nothing_of_speed():
    assert read("its stride looked smooth", "walker2d") == {("control effort", "positive", "low")}
    assert read("it strode along", "walker2d") == {("speed", "positive", "high")}


def test_distance_to_go_names_the_goal_distance():
    assert task_language("social_nav").resolve("distance-to-go").name == "distance to goal"
