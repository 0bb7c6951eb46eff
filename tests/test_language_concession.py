"""Offline rules for researchers' comparisons of two labelled videos: concessions and the side
they put a point on, labels by number or noun, a label alone as the choice, and statements of
both videos in one clause."""

from offline_reading import read

from predilect_jax.language.tasks import task_language
from predilect_jax.language.text import _clauses, _compiled, normalise


# --- concessions ----------------------------------------------------------------------------

def test_a_conceded_point_counts_half_in_choosing_the_video():
    text = ("The left arm was smooth and calm, but it never reached the dot; "
            "the right arm reached it.")
    assert read(text, "reacher") == {("distance to target", "positive", "low"),
                                     ("control effort", "negative", "high")}


def test_a_point_granted_by_despite_is_a_drawback_of_the_choice():
    text = "I chose it despite its slower pace, because it kept away from people."
    assert read(text, "social_nav") == {("speed", "negative", "low"),
                                        ("distance to human", "positive", "high")}
    text = "Even though the other one got there sooner, this one kept away from people."
    assert ("speed", "negative", "low") in read(text, "social_nav")


def test_the_main_clause_after_a_concession_stands():
    assert read("Although it crouched a little, it never fell over.", "walker2d") == {
        ("torso height", "positive", "high")}


def test_a_concession_goes_on_through_a_participle():
    clauses = _clauses("although it lagged , dragging its feet , it kept upright", True)
    assert [c[2] for c in clauses] == ["although", "", ""]
    text = "Although the first walker crouched, dragging its feet, it went further than the second."
    assert ("torso height", "negative", "low") in read(text, "walker2d")


def test_while_between_two_videos_compares_and_concedes_nothing():
    text = "The left cheetah ran steadily to the right while the right one kept jerking."
    assert read(text, "halfcheetah") == {("speed", "positive", "high"),
                                         ("control effort", "positive", "low")}


# --- labels and the choice ------------------------------------------------------------------

def test_videos_named_by_number_or_as_rollouts_are_labels():
    assert read("Chose 2. Rollout 1 flailed its legs the whole time.", "halfcheetah") == {
        ("control effort", "positive", "low")}
    assert read("Chose B. A exhibits constant jitter, whereas B comes to rest.", "reacher") == {
        ("control effort", "positive", "low")}


def test_a_label_alone_as_a_sentence_names_the_choice():
    text = "B. A got closer to the dot, though it was a little shaky."
    assert read(text, "reacher") == {("distance to target", "negative", "high"),
                                     ("control effort", "positive", "low")}


def test_a_text_naming_only_b_chooses_by_what_it_says():
    assert read("B is the calmer of the two and lands on the dot.", "reacher") == {
        ("distance to target", "positive", "low"), ("control effort", "positive", "low")}


def test_picking_it_chooses_the_video_of_its_clause():
    text = "The left one kept falling, so despite the right one's twitchy gait I had to pick it."
    assert read(text, "walker2d") == {("torso height", "positive", "high"),
                                      ("control effort", "negative", "high")}


def test_each_statement_of_a_clause_naming_both_videos_is_about_the_label_before_it():
    text = "I chose video 1 because video 2 kept moving backwards."
    assert read(text, "halfcheetah") == {("speed", "positive", "high")}


# --- words ----------------------------------------------------------------------------------

def test_much_before_a_comparative_is_its_degree():
    assert read("its effort is much lower", "reacher") == {("control effort", "positive", "low")}


def test_magnitude_words_are_not_misspellings():
    assert read("it used a fraction of the energy", "walker2d") == {
        ("control effort", "positive", "low")}
    _, vocab, prefixes = _compiled(task_language("reacher"))
    assert normalise("it halted and i consider that", vocab, prefixes).split()[1::3] == [
        "halted", "consider"]


def test_barely_before_a_word_of_little_motion_stresses_it():
    assert read("The other one barely shuffled a metre.", "walker2d") == {
        ("speed", "positive", "high")}


def test_taller_is_torso_height():
    assert read("it had a taller posture", "walker2d") == {("torso height", "positive", "high")}


def test_a_label_with_a_possessive_stays_a_label():
    assert read("I chose B. A's legs flail constantly.", "walker2d") == {
        ("control effort", "positive", "low")}


def test_close_to_a_verdict_is_no_closeness():
    assert read("the two looked the same, so this was close to a coin flip", "social_nav") == set()
    assert read("the choice is close to arbitrary", "reacher") == set()


def test_a_steady_pace_is_no_statement_of_effort():
    assert read("it moved forward at a steady pace", "halfcheetah") == {
        ("speed", "positive", "high")}


def test_half_and_twice_say_a_magnitude():
    assert read("its effort is roughly half of the other's", "halfcheetah") == {
        ("control effort", "positive", "low")}
    assert read("it had no close calls", "social_nav") == {
        ("distance to human", "positive", "high")}


def test_a_clip_ending_before_it_reached_says_it_did_not():
    assert read("the clip ended before its fingertip reached the dot", "reacher") == {
        ("distance to target", "negative", "high")}


def test_an_explicit_judgement_is_not_undone_by_a_later_plain_statement():
    text = ("it passed people with a tighter clearance than I would normally like, "
            "yet never hit anyone")
    assert read(text, "social_nav") == {("distance to human", "negative", "low")}


def test_a_remark_on_how_the_video_was_shot_is_no_reason():
    assert read("I liked it; the camera followed the robot more steadily", "halfcheetah") == set()


def test_where_a_robot_stopped_is_no_statement_of_its_speed():
    assert read("it slowed and stopped right on the star", "social_nav") == {
        ("distance to goal", "positive", "low"), ("speed", "positive", "low")}
    assert read("it stopped right on the star", "social_nav") == {
        ("distance to goal", "positive", "low")}


def test_a_feature_named_as_what_matters_is_the_writers_preference():
    text = "Speed is what I care about; it was faster, and came closer to people than I would like"
    assert read(text, "social_nav") == {("speed", "positive", "high"),
                                        ("distance to human", "negative", "low")}


def test_steadier_progress_is_no_statement_of_effort():
    assert read("its forward progress was steadier", "halfcheetah") == {
        ("speed", "positive", "high")}
    assert read("its gait was steadier", "halfcheetah") == {("control effort", "positive", "low")}


def test_a_chattering_controller_and_wasted_actuation_spend_effort():
    assert read("its hind leg chatters against the ground", "halfcheetah") == {
        ("control effort", "negative", "high")}
    assert read("a waste of actuation", "reacher") == {("control effort", "negative", "high")}


def test_not_making_it_to_the_star_leaves_a_distance():
    assert read("it did not quite make it to the star", "social_nav") == {
        ("distance to goal", "negative", "high")}


def test_either_and_fair_are_not_misspellings():
    _, vocab, prefixes = _compiled(task_language("social_nav"))
    assert normalise("either one, to be fair", vocab, prefixes).split()[::4] == [
        "either", "be"] and "fair" in normalise("to be fair", vocab, prefixes)


def test_the_words_of_a_choice_before_the_other_one_are_about_the_chosen_one():
    text = "I'll take the slower one since the other kept thrashing"
    assert read(text, "halfcheetah") == {("speed", "negative", "low"),
                                         ("control effort", "positive", "low")}


def test_a_video_named_by_what_it_did_is_the_chosen_or_the_other_one():
    text = "I went for the slower walker, because the fast one kept flailing its legs"
    assert read(text, "walker2d") == {("speed", "negative", "low"),
                                      ("control effort", "positive", "low")}


def test_far_as_a_degree_is_no_distance():
    assert read("its arm used far too much force", "reacher") == {
        ("control effort", "negative", "high")}
    assert read("it was by far the calmer arm", "reacher") == {
        ("control effort", "positive", "low")}


def test_moving_steadily_is_a_manner_of_progress_not_of_effort():
    assert read("it moved steadily to the right", "halfcheetah") == {
        ("speed", "positive", "high")}


def test_twice_the_distance_is_progress():
    assert read("it covered roughly twice the distance", "walker2d") == {
        ("speed", "positive", "high")}


def test_losing_time_is_a_cost_not_a_lost_robot():
    assert read("it lost some time by moving slower, a cost I accept", "social_nav") == {
        ("speed", "negative", "low")}


def test_common_words_are_not_misspellings():
    _, vocab, prefixes = _compiled(task_language("social_nav"))
    assert normalise("I would rank them the same kind", vocab, prefixes) == (
        "i would rank them the same kind")


def test_a_remark_on_robots_in_general_is_a_preference_not_a_statement():
    text = "It did not rush; a lower speed around people gives them time to react."
    assert read(text, "social_nav") == {("speed", "positive", "low")}
    text = "It went fast. A robot that hurries is annoying."
    assert read(text, "social_nav") == {("speed", "negative", "high")}


def test_a_statement_before_a_clauses_first_label_is_about_the_video_before():
    text = ("I picked B, because the robot there gave people a generous margin, unlike "
            "the way video A did")
    assert read(text, "social_nav") == {("distance to human", "positive", "high")}


def test_praise_of_a_quantity_gives_its_good_extreme_but_no_value_without_a_direction():
    assert read("it walked at a respectable pace", "walker2d") == {
        ("speed", "positive", "high")}
    assert read("it reached the star at a reasonable speed", "social_nav") == {
        ("distance to goal", "positive", "low")}


def test_more_words_of_posture_and_pace():
    assert read("its torso stayed vertical", "walker2d") == {("torso height", "positive", "high")}
    assert read("it sank into a squat", "walker2d") == {("torso height", "negative", "low")}
    assert read("the other one barrelled down the hall", "social_nav") == {
        ("speed", "positive", "low")}
    assert read("it out-paces the other one", "halfcheetah") == {("speed", "positive", "high")}


def test_after_a_label_named_only_as_an_object_the_subject_stays():
    text = ("Video B is calmer - the arm moves in one sweep instead of the flailing in "
            "video A - and it still lands on the dot")
    assert read(text, "reacher") == {("control effort", "positive", "low"),
                                     ("distance to target", "positive", "low")}
