"""Offline rules for plain and hurried writing: a run-on sentence's second subject ("it ran
forward lol the other one barely moved"), videos named by a bare side ("Left makes more
progress", "Pref R."), "run" as one of the videos, comparisons with the other's quantity
("twice the ground of the other"), and the words of the ninth round (crowding, actuators at
their limits, "got going", proxemic distance)."""

import pytest
from offline_reading import read

from predilect_jax.language.text import _clauses


def test_an_interjection_ends_a_clause():
    assert [c for _, c in _clauses("it ran forward lol the other one barely moved")] == [
        "it ran forward", "the other one barely moved"]


@pytest.mark.parametrize("text,task,expected", [
    ("it actually ran forward lol the other one barely moved", "halfcheetah",
     {("speed", "positive", "high")}),
    ("it got to the star the other one never did", "social_nav",
     {("distance to goal", "positive", "low")}),
    # tied to the first subject: a comparison, or what the other did named as a thing
    ("it was faster than the other one and smoother", "halfcheetah",
     {("speed", "positive", "high"), ("control effort", "positive", "low")}),
    ("every stride looks planned, none of that leg mashing the other one did, and it's quicker "
     "too", "halfcheetah", {("speed", "positive", "high"), ("control effort", "positive", "low")}),
])
def test_a_run_on_sentence_starts_a_new_subject_at_the_other_one(text, task, expected):
    assert read(text, task) == expected


@pytest.mark.parametrize("text,task,expected", [
    ("Left makes more forward progress, although it's hunched over the whole time. Right stands "
     "but basically doesn't go anywhere.", "walker2d",
     {("speed", "positive", "high"), ("torso height", "negative", "low")}),
    ("Pref R. L doesn't really go anywhere; it rocks back and forth in place.", "halfcheetah",
     {("speed", "positive", "high")}),
    ("Right is jerky as hell, chatter at both joints. Left is smooth. Left it is.", "reacher",
     {("control effort", "positive", "low")}),
    ("Right converges, but the approach is jittery. Left is smoother but its tip hovers just off "
     "the target. Meh, going with right.", "reacher",
     {("distance to target", "positive", "low"), ("control effort", "negative", "high")}),
    # a side that is a direction or a verb is no label
    ("left plenty of room for people", "social_nav", {("distance to human", "positive", "high")}),
])
def test_a_bare_side_names_a_video(text, task, expected):
    assert read(text, task) == expected


@pytest.mark.parametrize("text,task,expected", [
    ("Both runs look identical to me.", "halfcheetah", set()),
    ("Chosen run reached the star.", "social_nav", {("distance to goal", "positive", "low")}),
    ("the runs were fast", "halfcheetah", {("speed", "positive", "high")}),
    ("it can run", "halfcheetah", {("speed", "positive", "high")}),
])
def test_run_after_a_determiner_is_a_video(text, task, expected):
    assert read(text, task) == expected


@pytest.mark.parametrize("text,task,expected", [
    ("Covered roughly twice the ground of the other in the same interval.", "halfcheetah",
     {("speed", "positive", "high")}),
    ("Frantic. Still out-ran the other.", "halfcheetah",
     {("speed", "positive", "high"), ("control effort", "negative", "high")}),
])
def test_a_comparison_with_the_others_quantity_is_about_this_one(text, task, expected):
    assert read(text, task) == expected


@pytest.mark.parametrize("text,task,expected", [
    ("Didn't rush. Didn't crowd anyone. Got there.", "social_nav",
     {("speed", "positive", "low"), ("distance to human", "positive", "high"),
      ("distance to goal", "positive", "low")}),
    ("it crowded one pedestrian a bit", "social_nav", {("distance to human", "negative", "low")}),
    ("The other robot shouldered past that woman.", "social_nav",
     {("distance to human", "positive", "high")}),
    ("it zoomed thru the hallway and got there first", "social_nav",
     {("speed", "positive", "high"), ("distance to goal", "positive", "low")}),
    ("it hit the goal way before the other did", "social_nav",
     {("distance to goal", "positive", "low")}),
    ("Prefer right. It terminates at the star, whereas left stalls a couple of metres short.",
     "social_nav", {("distance to goal", "positive", "low")}),
    ("it stalled halfway", "halfcheetah", {("speed", "negative", "low")}),
    ("It went backwards at first. Ended up well ahead anyway.", "halfcheetah",
     {("speed", "positive", "high")}),
    ("It scrabbles in place for a while before getting going.", "halfcheetah",
     {("speed", "negative", "low"), ("control effort", "negative", "high")}),
    ("I went with right since it's almost as quick with a fraction of the effort; left gets "
     "there by slamming every actuator to its limits.", "halfcheetah",
     {("speed", "negative", "low"), ("control effort", "positive", "low")}),
    ("I'd estimate maybe 30% less motion for the same end result.", "reacher",
     {("control effort", "positive", "low")}),
])
def test_words_of_the_ninth_round(text, task, expected):
    assert read(text, task) == expected


def test_proxemic_distance_and_standoff_are_names_of_the_distance_to_people():
    from predilect_jax.language.tasks import task_language
    task = task_language("social_nav")
    feature = task.feature("distance to human")
    assert {"proxemic distance", "standoff", "separation"} <= set(feature.synonyms)
    assert read("Kept a larger standoff from people than the other one.", "social_nav") == {
        ("distance to human", "positive", "high")}


@pytest.mark.parametrize("text,task,expected", [
    ("This one nails the target.", "reacher", {("distance to target", "positive", "low")}),
    ("I liked how quietly it moved, though it ended maybe a finger-width off the target.",
     "reacher", {("control effort", "positive", "low"), ("distance to target", "negative", "high")}),
    ("this one went straight to it no extra moves", "reacher",
     {("distance to target", "positive", "low"), ("control effort", "positive", "low")}),
    ("lowkey the same speed but this one looked less tired", "halfcheetah",
     {("control effort", "positive", "low")}),
    ("Graceful weaving, though it cut it a little close with the guy near the end.", "social_nav",
     {("distance to human", "negative", "low")}),
    ("A person walking by had to step aside for the other robot.", "social_nav",
     {("distance to human", "positive", "high")}),
    ("It did keep well clear of everybody.", "social_nav",
     {("distance to human", "positive", "high")}),
    ("i picked it cuz it moved at a chill pace", "social_nav", {("speed", "positive", "low")}),
    ("Throughput poor though, it crawled along.", "social_nav", {("speed", "negative", "low")}),
    ("It shuffled along, slow, but it never went over.", "walker2d",
     {("speed", "negative", "low"), ("torso height", "positive", "high")}),
    ("Torso held at a constant height; good postural stability.", "walker2d",
     {("torso height", "positive", "high")}),
    # a video chosen by what it did, its label given elsewhere
    ("Rollout A misses the target by a clear margin but is calm; rollout B nails it with a lot "
     "of frantic motion. I value the calm one more.", "reacher",
     {("distance to target", "negative", "high"), ("control effort", "positive", "low")}),
])
def test_words_of_the_ninth_round_for_each_task(text, task, expected):
    assert read(text, task) == expected


@pytest.mark.parametrize("text,task", [
    # ordinary words near the new cue words are not "corrected" into them
    ("It held a metre from every pedestrian throughout.", "social_nav"),
    ("like an old dog on a hot day", "reacher"),
    ("it ran up the hill", "halfcheetah"),
])
def test_ordinary_words_are_not_corrected_into_cue_words(text, task):
    from predilect_jax.language.tasks import task_language
    from predilect_jax.language.text import _compiled, _targets, normalise
    language = task_language(task)
    _, vocab, prefixes = _compiled(language)
    assert normalise(text, vocab, prefixes, _targets(language)).split() == \
        normalise(text, [], ()).split()


@pytest.mark.parametrize("text,expected", [
    # where a slow pace was kept is no closeness to people
    ("Lower speed through the crowded section, which is what I'd want.",
     {("speed", "positive", "low")}),
    ("it kept a slow, deliberate pace through the crowd", {("speed", "positive", "low")}),
    # but going through the crowd, or close to someone, still is
    ("it went right through the people", {("distance to human", "negative", "low")}),
    ("it went kind of close to someone but it got to the star",
     {("distance to human", "negative", "low"), ("distance to goal", "positive", "low")}),
    # where it stopped, however the gap is measured, is no slowness
    ("It stopped perhaps two metres short of the star.", {("distance to goal", "negative", "high")}),
    ("right one stalled ~2 m short. left got to the star",
     {("distance to goal", "positive", "low")}),
    ("This one didn't beat around the bush. Straight to the star, and sharpish too.",
     {("distance to goal", "positive", "low"), ("speed", "positive", "high")}),
    ("This robot is more gentle with the people, it goes around them with big space.",
     {("distance to human", "positive", "high")}),
])
def test_social_navigation_places_and_stops(text, expected):
    assert read(text, "social_nav") == expected


@pytest.mark.parametrize("text,task,expected", [
    # a safe pace is no distance kept
    ("slower = safer", "social_nav", {("speed", "positive", "low")}),
    ("Slower, more deliberate velocity profile. I would call it the safer of the two.",
     "social_nav", {("speed", "positive", "low")}),
    # but safety across a contrast, or with no slowness before it, still is
    ("it was slow but it was safe around people", "social_nav",
     {("speed", "negative", "low"), ("distance to human", "positive", "high")}),
    ("it felt safe", "social_nav", {("distance to human", "positive", "high")}),
    # a statement about both videos gives way to one about this one
    ("Both fell eventually; this one remained standing longer.", "walker2d",
     {("torso height", "positive", "high")}),
    # a magnitude that is also a negator is not counted twice
    ("with essentially zero forward displacement after the first second", "walker2d",
     {("speed", "negative", "low")}),
    # "I'll grant it that" has no subject of its own
    ("The other one was not frantic, I'll grant it that, but it barely moved forward.",
     "halfcheetah", {("speed", "positive", "high"), ("control effort", "negative", "high")}),
    ("The chosen one terminates near the star, whereas the alternative stalled about halfway "
     "down the corridor.", "social_nav", {("distance to goal", "positive", "low")}),
    ("Stopped about 1.5 m from the target, but the other one ran into someone.", "social_nav",
     {("distance to goal", "negative", "high"), ("distance to human", "positive", "high")}),
    ("Tip position error appeared to be within about 1 cm at the end of the clip.", "reacher",
     {("distance to target", "positive", "low")}),
    ("its final displacement from the dot was smaller", "reacher",
     {("distance to target", "positive", "low")}),
])
def test_safety_both_and_measures(text, task, expected):
    assert read(text, task) == expected


@pytest.mark.parametrize("text,task,expected", [
    ("I did not care for either of them really. Both rather clumsy in their different ways.",
     "social_nav", set()),
    ("Meh. Nothing stood out.", "walker2d", set()),
    ("Legs were flailing wildly just to keep balance.", "walker2d",
     {("control effort", "negative", "high")}),
    ("it stayed balanced the whole way", "walker2d", {("torso height", "positive", "high")}),
    ("it was kinda twitchy near the end, shaking", "reacher",
     {("control effort", "negative", "high")}),
    ("Economical trajectory, close to minimum-jerk.", "reacher",
     {("control effort", "positive", "low")}),
])
def test_idioms_that_look_like_cues(text, task, expected):
    assert read(text, task) == expected


def test_so_respect_is_no_distance_kept():
    found = read("this one was laggy slow but it parked right on the star so respect", "social_nav")
    assert {f for f, _, _ in found} == {"speed", "distance to goal"}


@pytest.mark.parametrize("text,task,expected", [
    # what a choice was taken over, the chosen one was not
    ("Went slower but seemed less wasteful w/ its movement - I'd take efficient over fast",
     "halfcheetah", {("speed", "negative", "low"), ("control effort", "positive", "low")}),
    # an inverter inside a cue phrase
    ("wasted less energy, not as jittery", "reacher", {("control effort", "positive", "low")}),
    # a pair of words opening a sentence stays one clause
    ("Slow and steady is fine by me, it moved its legs calmly.", "halfcheetah",
     {("speed", "positive", "low"), ("control effort", "positive", "low")}),
    ("Slow and steady wins the race", "social_nav", {("speed", "positive", "low")}),
    ("fast and it hit someone", "social_nav",
     {("speed", "negative", "high"), ("distance to human", "negative", "low")}),
    # "lean" names the chosen one
    ("The second is faster but looks really twitchy, high action magnitudes everywhere. I still "
     "lean second because it actually runs forward.", "halfcheetah",
     {("speed", "positive", "high"), ("control effort", "negative", "high")}),
])
def test_choices_over_and_pairs(text, task, expected):
    assert read(text, task) == expected


@pytest.mark.parametrize("text,expected", [
    # "coming the other way" is a direction, not the other video
    ("A is quick and decisive but cuts off the pedestrian coming the other way; B is slower and "
     "gives way. I'd take B. Neither quite reaches the star, but B finishes closer.",
     {("distance to goal", "positive", "low"), ("distance to human", "positive", "high"),
      ("speed", "positive", "low")}),
    # "half a metre" is a measure, not half the clearance
    ("Chose A. B clipped the shoulder of the pedestrian, whereas A widened its lateral clearance "
     "to what looked like half a metre before passing.",
     {("distance to human", "positive", "high")}),
    # a verdict that names the choice
    ("The robot on the right plows straight through the group near the doorway. No contest, left.",
     {("distance to human", "positive", "high")}),
])
def test_labelled_social_navigation(text, expected):
    assert read(text, "social_nav") == expected


@pytest.mark.parametrize("text,expected", [
    # an overshoot is the way there; where the arm ended decides
    ("it reached the red thing quicker even tho it overshot a lil",
     {("distance to target", "positive", "low")}),
    ("Accurate, but it overshoots and corrects repeatedly; that oscillation is wasted actuator "
     "work.", {("distance to target", "positive", "low"), ("control effort", "negative", "high")}),
    ("it overshot the target", {("distance to target", "negative", "high")}),
    ("The other one overshot and never came back within tolerance.",
     {("distance to target", "positive", "low")}),
])
def test_an_overshoot_gives_way_to_where_the_arm_ended(text, expected):
    assert read(text, "reacher") == expected


@pytest.mark.parametrize("text,task,expected", [
    ("It moved slowly and stayed a safe distance from everyone.", "social_nav",
     {("speed", "positive", "low"), ("distance to human", "positive", "high")}),
    ("it went full speed through the crowd", "social_nav",
     {("speed", "negative", "high"), ("distance to human", "negative", "low")}),
    ("Others would prefer right, but I chose A because B bumped into a man.", "social_nav",
     {("distance to human", "positive", "high")}),
    ("Rollout A is not calm; rollout B is. I value the calm one more.", "reacher",
     {("control effort", "positive", "low")}),
    ("Left runs, right crawls.", "halfcheetah", {("speed", "positive", "high")}),
    ("it was almost as jerky as the other one", "reacher", {("control effort", "negative", "high")}),
    ("I picked this one because it glided over smoothly", "reacher",
     {("control effort", "positive", "low")}),
    ("it stalled for a short while", "halfcheetah", {("speed", "negative", "low")}),
    ("it never fell the other one fell constantly", "walker2d",
     {("torso height", "positive", "high")}),
    ("It ran forward hehehe the other one barely moved", "halfcheetah",
     {("speed", "positive", "high")}),
    ("it pinned the target", "reacher", set()),
    ("within a few seconds it was flailing", "reacher", {("control effort", "negative", "high")}),
    ("it was slow to get going", "halfcheetah", {("speed", "negative", "low")}),
    ("poor stability, it wobbled", "walker2d",
     {("torso height", "negative", "low"), ("control effort", "negative", "high")}),
    ("it stopped about .5 m from the star", "social_nav", {("distance to goal", "negative", "high")}),
])
def test_review_cases(text, task, expected):
    assert read(text, task) == expected


def test_a_thing_the_other_did_is_no_new_subject():
    assert [c for _, c in _clauses("it avoided the near collision the other one had")] == [
        "it avoided the near collision the other one had"]
