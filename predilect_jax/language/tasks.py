"""The words of each task: its context for the prompt and, per env feature, the names, cue
phrases and preferred direction the language layer reads (``LanguageFeature``). Envs declare
only their feature columns (``feature_names``, ``feature_directions``); the language of a task
lives here, and ``task_language`` returns a task's, with a loaded vocabulary file's words.
"""

from __future__ import annotations

from predilect_jax.language.cues import (EFFORT_ALIASES, EFFORT_HIGH, EFFORT_LOW, EFFORT_SYNONYMS,
                                         FORWARD_HIGH, FORWARD_LOW, FORWARD_SPEED_ALIASES,
                                         SPEED_HIGH, SPEED_LOW)
from predilect_jax.language.registry import LanguageFeature, TaskLanguage


def _social_nav() -> TaskLanguage:
    return TaskLanguage(
        task="social_nav",
        context=("You are a robot navigating a corridor with humans walking around trying to "
                 "reach the goal/star."),
        features=(
            LanguageFeature(
                "distance to goal", "goal_distance", -1,
                synonyms=("goal distance", "distance to star", "distance to the goal",
                          "distance from goal", "g dist", "g.dist", "goal", "star"),
                aliases=("distance to destination", "remaining distance", "goal progress",
                         "distance-to-go", "distance to go",
                         "progress to goal", "destination", "target distance", "target"),
                low=("reached the goal", "reach* the star*", "reach* the goal", "reach* it",
                     "got the star*", "get the star*", "got both", "got all", "got two",
                     "got 2", "get both", "collect*", "pick* up", "grabbed", "grab*",
                     "took the star*", "captured", "made it to the star*",
                     "made it to the goal", "made it to the end", "made it there",
                     "make it to the star*", "make it to the goal",
                     "went to the star*",
                     "went to the goal", "went for the star*", "went straight",
                     "closer to the goal", "closer to the star*", "close to the goal",
                     "close to the star*", "near the goal", "near the star*", "toward* the goal",
                     "toward* the star*", "directly", "direct route", "direct path",
                     "shortest", "efficient path", "found the star*", "found the goal",
                     "hit the star*", "hit the goal", "hit the mark*", "hit its mark",
                     "hit the target", "hit the finish", "touched the star*", "completed", "finished",
                     "accomplished", "achieved", "task done", "did the task", "scored",
                     "stars", "star", "goal", "goals", "focused", "on track",
                     "on the star*", "onto the star*", "on the mark", "on the marker",
                     "tagged the star*", "tag* the star*", "parked on", "arriv*", "got there",
                     "closer to where", "close to where", "ended closer", "ended up closer",
                     "destination", "finish line", "end point", "endpoint", "reach* the end",
                     "did finish", "finish first", "reach*", "got to it", "got to the star*",
                     "get to the star*", "gets to the star*", "straight to", "onto its mark",
                     "on its mark", "all the way to the star*",
                     "all the way to the goal", "all the way there", "all the way to the end",
                     "got closer", "gets closer",
                     "came closer", "got nearer", "closed the distance", "closed in on",
                     "closer to the target", "finish* closer", "end* closer", "end* up closer",
                     "close to the target", "near the target", "on the target",
                     "within a body length of the star*", "within a body length of the goal",
                     "within a body length of it", "within about a body length of it"),
                high=("missed the star*", "miss* the goal", "miss* the star*", "far from the goal",
                      "far from the star*", "further from the goal", "further from the star*",
                      "farther from the goal", "farther from the star*", "away from the goal",
                      "away from the star*",
                      "lost", "wander*", "aimless*", "ignored the star*", "ignored the goal",
                      "wrong way", "wrong direction", "went backwards", "turned back",
                      "detour*", "roundabout", "circl*", "got distracted", "distracted",
                      "never got to", "never got there", "no star*", "zero star*", "no goal*",
                      "off course",
                      "strayed", "went past", "passed the star*", "overshot",
                      # part of the way only ("halfway through the video" says nothing)
                      "made it halfway", "got halfway", "get halfway", "went halfway",
                      "only halfway", "halfway there", "halfway down", "halfway across",
                      "halfway to", "partway", "part of the way", "stopped short",
                      "metres from the", "meters from the", "feet from the", "steps from the",
                      "m from the star*", "m from the goal", "m from the target", "m short of",
                      "stop* short", "short of the", "pulled up short", "pull* up short",
                      "shy of the", "ran out of road", "turn* around", "not finish")),
            LanguageFeature(
                "distance to human", "human_distance", +1,
                synonyms=("human distance", "distance to humans", "distance to people",
                          "distance from human", "distance from humans", "h dist", "h.dist",
                          "distance to person", "personal space", "safety", "safe distance",
                          "margin", "clearance", "gap", "min clearance", "minimum clearance",
                          "min gap", "minimum gap", "standoff", "separation", "spacing",
                          "proxemic distance", "proxemics", "personal envelope"),
                aliases=("distance to pedestrians", "pedestrian distance", "clearance",
                         "social distance", "collision avoidance", "human", "person", "people",
                         "pedestrian", "crowd", "distance to nearest agent"),
                high=("avoid*", "kept its distance", "kept distance", "kept a distance",
                      "kept away", "kept clear", "stayed away", "stayed clear", "steer* clear",
                      "gave space", "gave them space", "gave room", "gave way", "give* way",
                      "made way",
                      "enough space", "enough room", "more space", "more room",
                      "plenty of room", "plenty of space", "lots of room", "lots of space",
                      "a lot of room", "a lot of space", "ample room", "ample space",
                      "far from", "further from", "farther from", "away from people",
                      "away from humans",
                      "away from them", "away from everybody", "away from everyone",
                      "away from the crowd", "away from pedestrians", "hug* the wall",
                      "keep* clear", "stay* clear", "give* people space", "give* people room",
                      "give* them space", "give* them room", "give* everyone space",
                      "give* everyone room", "gave their space", "give* their space",
                      "gave their room", "give* their room",
                      "respect*", "polite*", "courteous*", "considerate",
                      # "careful" alone is a manner of moving ("slow and careful"); around people
                      # it is a distance kept
                      *(f"{c} {w}" for c in ("careful*", "cautious*", "gentle*")
                        for w in ("around", "near", "with", "of", "round", "past", "between",
                                  "not to", "among")),
                      "safe*", "went around", "walked around",
                      "moved around", "around them", "around people", "around the human*",
                      "dodg*", "evad*", "yield*", "waited", "let them pass", "let them go",
                      "let through", "let pass",
                      "let people pass", "no collision*", "collision free", "collision-free",
                      "without hitting", "wide berth", "berth", "gap", "clearance",
                      "maneuver*", "manoeuvr*", "navigat* around", "swerv*", "sidestep*",
                      "out of the way", "out of their way", "longer distance", "of room",
                      "of space",
                      "out of everyone", "out of people", "out of everybody", "bubble*",
                      "hung back", "hang* back", "went round", "go round", "goes round",
                      "excuse me", "without ever tripping", "mak* way", "buffer",
                      "keep* its distance",
                      "keep* distance"),
                low=("hit*", "bump*", "collid*", "collision*", "crash*", "ran into", "run into",
                     "runs into", "running into", "walked into", "went into", "drove into",
                     "bashed", "smash*", "knocked", "struck", "touch* a human", "touch* people",
                     "touch* someone", "touch* the human*", "brush*", "close to people",
                     "close to humans", "close to the human*", "close to someone",
                     "close to a human", "close to them", "near people", "near humans",
                     *(f"{p} {h}" for p in ("close to", "closer to", "near", "got near")
                       for h in ("a man", "a woman", "a pedestrian", "a person", "a kid",
                                 "a child", "anyone", "anybody", "everyone", "pedestrians",
                                 "the gentleman", "the lady", "a lady", "the girl", "the boy",
                                 "that lady", "that man", "that woman", "that guy", "the man",
                                 "the woman", "any of the pedestrians", "any of the people",
                                 "any pedestrian*",
                                 "student*", "folk*", "a group", "the group", "a family",
                                 "shopper*", "a guy", "the guy", "dude*", "grandm*", "granny",
                                 "a couple", "patient*", "visitor*", "nurse*", "walker*",
                                 "somebody", "someone")),
                     "for comfort",
                     "near the human*", "closer to the human*", "closer to people",
                     "too close", "so close", "very close", "got close", "close behind",
                     "right behind", "close call*", "close pass*", "invad*", "intrud*",
                     "rude*", "aggressive*", "pushed", "push*", "shov*",
                     "cut off", "cut in front", "cutting", "in the way", "in their way",
                     "blocked", "block*", "unsafe", "dangerous*", "reckless*", "scar*",
                     "almost hit", "nearly hit", "grazed", "clipped", "rammed", "plowed",
                     "bulldoz*", "plough*", "plow*", "nearly clip*", "almost clip*", "tailgat*",
                     "straight through", "through the crowd",
                     "through a crowd", "through people", "through the people", "through them",
                     "through the humans", "in way", "ran over", "run over", "running over",
                     "bodycheck*", "body check*", "shoulder check*", "shouldercheck*",
                     "elbow*", "rubbed", "rub* shoulders", "squeez*", "thread* between",
                     *(f"crowd {h}" for h in ("anybody", "anyone", "people", "someone",
                                              "somebody", "them", "him", "her", "everyone",
                                              "a pedestrian", "one pedestrian", "pedestrians",
                                              "the pedestrian*", "a person", "the person",
                                              "the guy", "the man", "the woman", "the lady")),
                     "shouldered", "shouldering", "shoulder* past", "shoulder* through",
                     "entered anyone", "entered someone", "entered people", "entered their",
                     "mow*", "knock* into", "knocking", "barrel* into", "barrel* through",
                     "cut people up", "cut someone up", "cut them up", "cut it close",
                     "right against", "up against", "bunched up", "had to step aside",
                     "had to step out", "had to step back", "had to move aside",
                     "had to move out of", "had to get out of", "had to jump out",
                     "had to jump back",
                     "through humans",
                     "through pedestrians",
                     "through folk*", "through everyone", "arm* reach", "inches",
                     "contact", "menace", "arm* length", "bother* anyone", "bother* anybody",
                     "bother* people", "bother* someone", "lung* at", "heels", "near miss*",
                     "skimm*", "barg*", "jostl*", "nudg*", "clips a", "clipping a", "clips someone",
                     "clipping someone", "clips them", "clipping them", "nearly clipping",
                     "to spare", "shoulders its way", "shouldered its way", "bonk*",
                     "bowling ball", "scratch", "laid a finger", "lay a finger", "cut across",
                     "disturb*", "touch* anyone", "touch* anybody", "touch* a person", "ram",
                     "ramming", "hurt*", "injur*")),
            LanguageFeature(
                "speed", "speed", 0,
                synonyms=("velocity", "pace", "movement speed", "throughput"),
                aliases=("robot speed", "linear speed", "linear velocity", "travel speed",
                         "speed of motion"),
                # "got there first" is the goal's ("got there") here
                high=tuple(p for p in SPEED_HIGH if p != "got there first")
                + ("quick route", "redlin*", "throttle", "sprint*", "jogging speed",
                   "jogging pace", "jog*", "kept moving", "keeps moving",
                   "kept going", "keeps going", "kept rolling", "never stopped"),
                low=SPEED_LOW + ("took a while", "took long", "waited too long", "stood still",
                                 "standing still", "stand still", "kept still", "unhurried",
                                 "in no hurry", "measured pace", "steady pace", "nice and steady",
                                 "crowd flow", "with the flow",
                                 "pace of the crowd", "chill*")),
        ),
    )


def _reacher() -> TaskLanguage:
    return TaskLanguage(
        task="reacher",
        context=("You are a two-jointed robot arm that must move its fingertip to a target "
                 "point on a table."),
        features=(LanguageFeature(
            "distance to target", "fingertip_distance", -1,
            synonyms=("target distance", "distance to goal", "distance from target",
                      "fingertip distance", "distance", "error", "final error", "tip error",
                      "position error", "steady state error", "final displacement",
                      "displacement from the target", "displacement from the dot"),
            aliases=("distance to the target", "fingertip to target distance", "reach error",
                     "distance error", "finger distance", "tip distance", "goal error",
                     "error to target", "end effector distance"),
            high=("far", "farther", "further", "far away", "away from the target",
                  "away from the goal", "away from the dot", "away from the point",
                  "off target", "off the target", "missed", "miss*", "overshot", "overshoot*",
                  "wander*", "nowhere near", "not even close", "wrong direction",
                  "wrong way", "opposite direction", "strayed", "drifted", "distant",
                  "circl*", "off by", "way off", "stop* short", "short of the", "whiff*",
                  "beside the dot", "beside the target", "to the side of", "off the spot",
                  "off the dot", "off the mark", "off the point", "just short",
                  "undershoot*", "undershot", "fell short", "missed the mark", "wide of",
                  "outside the", "just outside", "hover*", "stop* before the",
                  # a small miss, measured ("parks a couple cm off", "a finger-width off")
                  "finger* width off", "width off", "cm off", "centimet* off", "inch* off",
                  "mm off", "millimet* off", "over shot"),
            low=("close", "closer", "closest", "near", "nearer", "nearby", "reach*", "touch*",
                 "got to", "got there", "made it", "arrived", "on target", "on the target",
                 "onto the", "on the dot", "on the point", "on the mark", "settl*", "find* the",
                 "on the marker", "dead centre", "dead center", "centre of the",
                 "center of the",
                 "hit the target", "hit the goal", "hit the dot", "hit the point",
                 "right on", "accurate*", "precise*", "precision", "exactly", "found the",
                 "went to the target", "went to the goal", "went straight to", "nail*",
                 "straight there", "straight for",
                 "stayed on", "stayed at", "held its position", "pointed at", "landed on",
                 "toward* the target", "toward* the goal", "toward* the dot",
                 "toward* the point", "to the target", "to the dot", "to the point",
                 "boop*", "tapped", "spot on", "bullseye", "bull eye", "dead on",
                 "pinpoint*", "parked on", "ended on", "ends on",
                 "ended up on", "ends up on", "finish* on", "finish* the job", "hit it",
                 "got within", "on the spot", "sat there on it", "onto the dot",
                 "down onto", "near enough", "finger* width", "hit the spot", "come* to rest on",
                 "came to rest on", "gets there", "get there", "pin point", "hit the thing",
                 "got the dot", "got the target", "got the point", "get the dot", "landed it",
                 "land* it", "within about", "within roughly", "within a", "within an")),
            LanguageFeature(
                "control effort", "control_effort", -1, synonyms=EFFORT_SYNONYMS,
                aliases=EFFORT_ALIASES,
                # an arm flailing or spinning around spends effort; one that holds still
                # spends none
                high=EFFORT_HIGH + ("spun", "spin*", "span round", "wiggl*", "round and round",
                                    "round in circles", "around in circles", "crazy", "whiz*",
                                    "whizz*",
                                        "flopping around", "flopped around", "flops around",
                                        "around and around"),
                low=EFFORT_LOW + ("held still", "stayed still", "kept still", "careful*",
                                  "stopped moving", "motionless", "lazy",
                                  "lazily", "barely moved", "hardly moved")),
        ),
    )


def _halfcheetah() -> TaskLanguage:
    return TaskLanguage(
        task="halfcheetah",
        context=("You are a two-legged cheetah robot in a simulator that must run forward as "
                 "fast as possible."),
        features=(LanguageFeature(
            "speed", "x_velocity", +1,
            synonyms=("forward velocity", "velocity", "forward speed", "x velocity", "pace",
                      "displacement", "forward displacement", "horizontal displacement",
                      "forward motion", "forward movement"),
            aliases=FORWARD_SPEED_ALIASES + ("running speed",),
            high=SPEED_HIGH + FORWARD_HIGH + ("ran forward", "gallop*", "bound*", "leap*"),
            # "calm*" and "wobbl*" are the control effort's; the verb "twitch" (no progress) is
            # the speed's,
            # the adjective "twitchy" (jittery motion) the control effort's
            low=tuple(p for p in SPEED_LOW if p not in EFFORT_LOW) + FORWARD_LOW + (
                "moved back", "in reverse", "reverse*", "flip*", "upside down", "on its back",
                "shuffl*",
                "fell over", "flop*", "wiggl*", "twitch")),
            LanguageFeature(
                "control effort", "control_effort", -1, synonyms=EFFORT_SYNONYMS,
                aliases=EFFORT_ALIASES,
                high=tuple(p for p in EFFORT_HIGH if p != "twitch*")
                + ("twitchy", "twitchi*"), low=EFFORT_LOW),
        ),
    )


def _walker2d() -> TaskLanguage:
    return TaskLanguage(
        task="walker2d",
        context=("You are a two-legged walking robot in a simulator that must walk forward as "
                 "fast as possible without falling."),
        features=(
            LanguageFeature(
                "speed", "x_velocity", +1,
                synonyms=("forward velocity", "velocity", "forward speed", "pace",
                          "displacement", "forward displacement", "horizontal displacement",
                          "forward motion", "forward movement"),
                aliases=FORWARD_SPEED_ALIASES + ("walking speed", "x velocity"),
                high=SPEED_HIGH + FORWARD_HIGH + ("walked forward", "walking forward", "kept walking", "strode", "striding",
                                                  "long stride", "long strides"),
                # "calm*" is the control effort's (calm steps)
                # "crawl*" is the torso height's (crawling on its knees)
                low=tuple(p for p in SPEED_LOW if p not in EFFORT_LOW and p != "crawl*")
                + FORWARD_LOW + ("shuffl*",)),
            LanguageFeature(
                "torso height", "torso_height", +1,
                synonyms=("height", "body height", "posture", "balance", "upright", "torso",
                          "stability", "postural stability"),
                aliases=("torso z", "z position of the torso", "torso elevation",
                         "standing height", "uprightness", "hip height", "torso altitude"),
                high=("upright", "vertical", "stood up", "stand* up", "stayed up",
                      "kept its balance",
                      "kept balance", "balanced", "stable", "stead*", "tall", "taller", "straight",
                      "on its feet", "on its legs", "up high", "standing", "stood",
                      "did not fall", "torso up", "body up", "body high", "held high",
                      "off the ground", "held itself up", "holds itself up",
                      "head up", "stayed standing", "stay* standing", "erect",
                      "head held high", "straight back", "bolt upright", "on its pins",
                      "stay standing", "remain* standing", "remain* upright", "keep* balance",
                      "keep* its balance", "stay* up", "constant height", "steady height"),
                low=("fell", "fall*", "collaps*", "crouch*", "squat*", "on the ground",
                     "on the floor",
                     "hit the ground", "knelt", "kneel*", "on its knee*", "to its knee*",
                     "on both knee*", "on one knee", "on the knee*", "knee walk*", "trip*",
                     "toppl*", "stumbl*",
                     "tumbl*", "hunch*", "bent over", "slump*", "crawl*", "lying", "lay down",
                     "face first", "went down", "faceplant*", "low to the ground",
                     "lost its balance", "lost balance", "lose its balance", "lose balance",
                     "unstable", "tip* over",
                     "tipped", "keel* over", "fell over", "flat on", "face plant*", "bent forward",
                     "lean* forward", "ate dirt", "eat* dirt", "ate the floor",
                     "eat* the floor", "hit the deck", "sat down", "sag*", "roll* over",
                     "stagger*", "drag* itself", "along the floor", "along the ground",
                     "across the floor", "leaning", "army crawl*", "slouch*", "stoop*",
                     "doubled over", "buckl*", "sprawl*", "splat*", "face down",
                     "the splits", "belly flop*", "bellyflop*", "like a seal", "bent double",
                     "bent in half", "was bent",
                     "is bent", "bit bent", "sitting",
                     "on floor", "doing the worm", "like a worm", "on its butt", "on its behind",
                     "on its bum", "on its backside", "stayed down", "stay* down",
                     "dropped to", "knee level", "went over", "go* over", "knock* over",
                     "knock* it over", "fell down", "falls down")),
            LanguageFeature(
                "control effort", "control_effort", -1, synonyms=EFFORT_SYNONYMS,
                aliases=EFFORT_ALIASES,
                # "stead*" stays the torso height's ("steady on its feet"); "wobbl*" is
                # effort here (a wobbly gait that stays up)
                high=EFFORT_HIGH, low=tuple(p for p in EFFORT_LOW if not p.startswith("stead"))),
        ),
    )


def _target() -> TaskLanguage:
    return TaskLanguage(
        task="target",
        context="You are an agent that must output the number shown to you.",
        features=(LanguageFeature(
            "error", "target_error", -1, synonyms=("target error", "mistake", "accuracy"),
            high=("wrong", "off", "inaccurate", "missed", "far", "error*", "mistake*"),
            low=("right", "correct", "accurate", "exact*", "precise*", "close", "matched")),
        ),
    )


TASKS: dict[str, TaskLanguage] = {t.task: t for t in (
    _social_nav(), _reacher(), _halfcheetah(), _walker2d(), _target())}


# tasks as a vocabulary file changed or declared them (``language.vocab.use_vocab``)
OVERRIDES: dict[str, TaskLanguage] = {}


def declared_language(task: str) -> TaskLanguage:
    """Task ``task``'s language as ``language.tasks`` declares it."""
    if task not in TASKS:
        from predilect_jax.language.declared import declared_by_env

        found = declared_by_env(task)  # an env of one's own, with the words it declares
        if found is not None:
            return found
        raise KeyError(f"unknown task {task!r}; allowed: {', '.join(TASKS)}, or an env of "
                       "your own (pkg.module:ClassName)")
    return TASKS[task]


def task_language(task: str) -> TaskLanguage:
    """Task ``task``'s language: as its env declares it, with a loaded vocabulary file's words
    (``language.vocab``); a task the vocabulary declares needs no env."""
    if task in OVERRIDES:
        return OVERRIDES[task]
    try:
        return declared_language(task)
    except KeyError as e:
        if OVERRIDES and str(e.args[0]).startswith("unknown task"):
            raise KeyError(f"{e.args[0]}, or from the vocabulary file: "
                           f"{', '.join(OVERRIDES)}") from None
        raise
