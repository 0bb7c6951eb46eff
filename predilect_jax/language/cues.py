"""Shared cue phrases, and the words the offline rules treat as modifiers.

Phrases are lower-case word sequences; a trailing ``*`` makes the last word a prefix.
"""

SPEED_HIGH = ("fast", "faster", "fastest", "quick", "quicker", "quickest", "quickly", "rapid*",
              "speedy", "speedier", "speeded", "sped", "high speed", "higher speed",
              "full speed", "top speed", "great speed", "good speed", "more speed", "zoom*",
              "rush*", "hurr*", "dash*", "race*", "racing", "swift*", "brisk*", "energetic*",
              "in a hurry", "ran", "running", "run", "speed up", "sped up", "accelerat*",
              "high pace", "faster pace", "quick pace", "fast pace", "high velocity",
              "more velocity", "bolt*", "flew", "flying", "blast*", "in no time",
              "sooner", "barrel*",
              # slang and images of speed
              "speedran", "speedrun*", "speed run*", "turbo", "full send", "mach", "zippy",
              "zippi*",
              "whiz*", "whizz*", "hurtl*", "careen*", "pelt*", "scoot*", "scurr*", "rocket*",
              "like lightning", "flat out", "top gear", "high gear", "open* up", "pushed on",
              "push* on", "hauled", "got there first", "in a flash", "decent clip",
              "good clip", "brisk clip", "quick clip", "fast clip", "at a clip", "nippy",
              "snappy", "spry", "hustl*", "scamper*", "breakneck", "warp speed", "lickety split",
              "like a bullet", "like the wind", "whoosh*",
              "like the clappers", "zipped", "zip along", "zipping", "greyhound", "in the dust",
              "got going", "getting going", "get going", "gets going", "got moving", "sharpish",
              "lot of zip", "much zip", "formula one", "f1 pace", "win* a race",
              "win* any race*", "win* the race", "won the race", "momentum")
# ("creepy" is no speed: "creep*" is spelt out)
SPEED_LOW = ("slow", "slower", "slowest", "slowly", "sluggish*", "crawl*", "crept", "creeping",
             "creep along", "creeps along",
             "low speed", "lower speed", "less speed", "slow pace", "slower pace",
             "low pace", "leisurely", "took its time", "taking its time", "took forever",
             "taking forever", "took ages", "take* its time", "take* their time",
             "took their time", "stall*", "stuck", "stopp*", "stop", "stops",
             "halt*", "paus*", "froze", "frozen", "hesitat*", "dawdl*", "lazy", "lazily",
             "slowed", "slow down", "slowed down", "snail", "low velocity", "not moving",
             "idle", "idling", "gentle", "gently", "cautious*", "careful pace", "calm*",
             # slang and images of slowness
             "sightseeing", "molasses", "laggy", "stroll*", "plod*", "ambl*", "mosey*",
             "trundl*", "chugg*", "tortoise", "turtle", "slowpoke", "glacial*", "coast*",
             "low gear", "brak*", "eas* off", "eased up", "hung back", "hang* back",
             "took longer", "takes longer", "poky", "pokey",
             "lumber*", "slog*", "inched", "inching", "waddl*", "at a crawl", "snail pace",
             "nowhere to be", "hang about", "hung about", "hanging about", "freez*",
             "chill pace",
             "hangs about")

# progress of a forward-moving body (cheetah, walker), added to its speed cues
FORWARD_HIGH = ("moved forward", "went forward", "covered more", "further", "farther",
                "more distance", "progress*", "sprint*", "go anywhere", "went anywhere",
                "get anywhere", "got anywhere", "long way", "longer distance", "long distance",
                "more ground", "went far*", "got far*", "get far*", "go far*", "gone far*",
                "mov* forward", "mov* ahead", "went ahead", "got ahead", "outran", "outpac*",
                "out pac*",
                "march*", "to the right", "cover* the whole", "covered ground",
                "cover* a lot of ground", "cover* the ground", "twice the distance",
                "double the distance", "twice as far", "eat* up ground", "ate up ground",
                "eat* up the ground", "ate up the ground", "headway", "gain* ground",
                "ground gained", "slid forward", "slide* forward", "as much distance",
                "as much ground", "much distance",
                "way ahead", "covered twice", "lop*", "won the race", "yards covered",
                "cover* ground", "good way along", "long way along", "metres covered",
                "meters covered", "eat* up", "ate up",
                "advanc*", "go* forward", "right way", "right direction", "correct direction",
                "forwards", "all the way across", "well ahead", "far ahead", "miles ahead",
                "ended up ahead", "ahead of the other", "ahead of it", "decent distance",
                "good distance", "some distance", "got distance",
                "edge of the screen", "off the screen", "off screen")
FORWARD_LOW = ("backward*", "went back", "in place", "stood still", "standing still",
               "did not move", "barely mov*", "hardly mov*", "no progress", "going nowhere",
               "got nowhere", "went nowhere", "go nowhere", "stood there", "stayed put",
               "stood in place", "standing in place",
               "stand* there", "sat there", "gave up", "give* up", "little gain", "no gain",
               "nothing to show",
               "little to show", "advanc* slowly", "advanc* little", "on place", "not moved", "never moved", "not move",
               "on the spot", "in one spot", "in one place",
               "little bit forward", "a little forward", "no go")

# control effort (sum of squared actions) of the MuJoCo bodies (reacher, cheetah, walker).
# "calm*" is effort here and speed in SPEED_LOW: a body with both features drops it from its
# speed cues (a calm gait is a low-effort one). An env drops from these the phrases its other
# features already use: walker's "stead*" (torso height), cheetah's verb "twitch" ("it just
# twitched": no progress; "twitchy" stays effort).
EFFORT_SYNONYMS = ("effort", "energy", "control cost", "energy use", "exertion", "torque",
                   "force", "action magnitude", "action norm", "actions", "actuation", "actuator",
                   "control signal", "power consumption", "power draw")
# names of the same quantity in feature lists (resolving names only; ``LanguageFeature.aliases``)
EFFORT_ALIASES = ("action magnitude", "action norm", "l2 norm of the action",
                  "squared action", "action cost", "ctrl cost", "control penalty",
                  "actuator effort", "actuation", "motor torque", "joint torque",
                  "energy consumption", "energy expenditure", "power use")
FORWARD_SPEED_ALIASES = ("x-axis velocity", "velocity along x", "horizontal velocity",
                         "forward progress", "forward motion", "forward reward", "x speed",
                         "progress", "displacement per step")
EFFORT_HIGH = ("flail*", "jerk*", "thrash*", "spasm*", "spastic*", "wasted effort",
               "wasted energy", "wast* effort", "wast* energy", "erratic*", "frantic*",
               "jitter*", "shak*", "convuls*", "violent*", "chaotic*", "a lot of effort",
               "lots of effort", "too much effort", "so much effort", "overexert*",
               "forceful*", "nois*", "vibrat*", "whip*", "twitch*", "wild*", "go* crazy",
               "chatter*",
               "wast* actuation", "waste of actuation", "wast* torque",
               "went crazy", "uncontroll*", "out of control", "wobbl*", "wast* movement*",
               "wast* motion*", "unnecessary movement*", "unnecessary motion*",
               "extra movement*", "extra motion*", "wasteful*", "hectic*", "burn* energy",
               "burn* through energy", "burn* effort", "energy hungry", "working hard",
               "work* so hard", "work* as hard", "work* too hard", "trying so hard",
               "kick*", "pump*", "all out", "oscillat*", "jumpy",
               "overcorrect*", "over correct*", "big swing*", "swinging motion*",
               # slang and images of a body working hard or wildly
               "spaz*", "fling*",
               "flung", "windmill*", "helicopter*", "seizure*", "having a fit", "brr*",
               "mash*", "doing the most", "strain*", "trembl*", "scrabbl*", "like mad",
               "madly", "nineteen to the dozen", "lost its mind", "burn* calories",
               "battery", "all over the place", "legs everywhere", "arms everywhere",
               "every which way", "revving", "revved", "over rev*", "juice",
               "guzzl*", "pistons", "choppy", "a lot of work", "lots of work", "hard work",
               "max torque", "maximum torque", "full torque", "fidget*", "squirm*", "writh*",
               "jolt*", "shudder*", "quiver*", "tryhard", "sweaty", "going ham", "redlin*",
               "frenz*", "manic*", "berserk", "haywire", "agitat*", "overwork*", "overdrive",
               "furious*", "strenuous*", "labored", "laboured", "huff*", "exhaust*",
               "eggbeater*", "egg beater*", "sewing machine", "flapping", "dancing",
               "waste of batter*", "worn out", "all elbows", "fuss",
               "heave*", "overcook*", "panick*", "flapped", "flaps", "abrupt*",
               "too much power", "so much power", "max power", "full power", "going mental",
               "went mental", "work* harder",
               "shook", "wast* moves", "too much work", "so much work",
               "wear* itself out", "wore itself out", "going nuts", "went nuts", "busy", "vigorous*",
               "overheat*",
               # actuators driven to their bounds, in an engineer's words
               "slam*", "saturat*", "to its limit*", "to the limit*", "at the limit*",
               "at its limit*", "pinned at the", "pinned at its", "pinned to the limit*",
               "maxed out", "maxing out", "bang bang", "tremor*",
               "energy hog", "power hog", "ton of power", "lot of power", "lots of power",
               "more motion", "more movement", "so much motion", "so much movement",
               "aggressive*", "extra move*", "doing too much", "tired itself out",
               "tiring itself out", "trying hard", "tries hard", "try hard", "too much moving",
               "so much moving", "much movement", "a lot of movement", "lots of movement",
               "crazy move*", "crazy leg*", "crazy movement*", "too much coffee", "caffein*",
               "much power", "spend* power", "spent power", "in circles", "back and forth",
               "back n forth")
# ("smoother" is spelt out beside "smooth*" so that a misspelling, "smother", corrects to it)
EFFORT_LOW = ("smooth*", "smoother", "efficient*", "effortless*", "fluid*", "graceful*",
              "stead*", "steady motion", "calm*", "controlled", "relaxed", "little effort",
              "less effort", "minimal effort", "economical*", "saved energy", "sav* energy",
              "conserv* energy", "controlled motion", "unforced", "disciplined", "gentle",
              "gently", "peaceful*", "tidy", "tidily", "elegant*", "clean", "cleanly", "glid*",
              "nothing wasted", "frugal*", "stingy", "poised", "composed", "deliberate*",
              "planned", "light touch", "economy of motion", "barely stirred", "serene*",
              "tranquil*", "placid*", "sparing*",
              "thrifty", "paces itself", "pace* itself", "one easy go", "easy go",
              "economy of movement", "nothing forced", "restful", "minimal movement*",
              "minimal motion", "minimal", "less motion", "less movement", "fewer movements",
              "chill*", "less crazy", "less tired", "quiet*")

# words that invert the value of a cue that follows them in the same clause
NEGATORS = ("not", "no", "never", "without", "nor", "neither", "hardly", "barely", "avoid",
            "avoided", "avoiding", "avoids", "prevent", "prevented", "prevents", "preventing",
            "dodged", "dodge", "dodging", "dodges", "evaded", "evade", "evading", "steered",
            "refused", "failed", "fail", "fails", "failing", "zero", "nothing",
            "none", "nobody", "lack", "lacked", "lacking", "instead")
# comparative words that invert ("less close" = farther) or keep ("more careful") a cue
INVERTERS = ("less", "fewer", "low", "lower", "smaller", "narrower", "reduced", "tighter", "shorter")
# words that mark a clause about the option that was not chosen
OTHER = ("other", "another", "rejected", "second", "alternative", "worse", "loser", "b")
# clause connectors that contrast (sentiment flips across them) and ones that join
CONTRAST = ("even if", "even though", "but", "although", "though", "however", "whereas", "while",
            "yet", "except", "despite", "unlike", "whilst", "albeit", "nonetheless", "nevertheless",
            "still")
JOIN = ("and", "also", "plus", "then", "as well", "too")
# explicit evaluation
NEGATIVE = ("too", "bad", "badly", "poor", "poorly", "worse", "worst", "terrible", "awful",
            "unfortunately", "sadly", "annoying", "annoyingly", "problem", "issue", "wish",
            "should have", "could have", "would have", "dislike", "disliked", "hate", "hated",
            "horrible", "dangerous", "dangerously", "unsafe", "scary", "risky", "reckless",
            "recklessly", "overly", "excessive", "excessively", "way too", "meh", "weird",
            "weirdly", "odd", "oddly",
            "awkward", "awkwardly", "clumsy", "clumsily", "sloppy", "pointless", "useless",
            "wasted", "waste", "downside", "drawback", "only problem", "not great", "not good",
            "could be", "needs to", "need to", "lacks", "flaw", "forever", "ages", "painfully",
            "frustrating", "frustratingly", "boring", "disappointing", "unacceptable",
            "than i would like", "than i would have liked", "than i like", "than i wanted",
            "than i want", "than i would want", "than i hoped", "than i expected",
            "for my taste", "for my liking", "creepy", "lost time", "lost some time",
            "a cost", "dawdled", "dawdling", "dawdles", "sluggish", "dithered", "dithering",
            "nervous", "uneasy", "worrying", "alarming")
POSITIVE = ("good", "great", "nice", "nicely", "well", "better", "best", "excellent", "liked",
            "like", "love", "loved", "prefer", "preferred", "fine", "perfect", "perfectly",
            "smooth", "smoothly", "safe", "safely", "efficient", "efficiently", "impressive",
            "awesome", "cool", "happy", "glad", "appreciate", "appreciated", "reasonable",
            "appropriate", "appropriately", "sensible", "paid off", "worth it", "thankfully",
            "luckily", "properly",
            "correctly", "decent", "solid", "ok", "okay", "fantastic", "amazing", "brilliant",
            "wonderful", "superb", "neat", "pleasant", "graceful", "gracefully", "give it that",
            "credit where")

# words after "a good" that make it a measure ("a good inch short of the target")
MEASURES = {"inch", "inches", "few", "yard", "yards", "foot", "feet", "metre", "meter", "metres",
            "meters", "way", "distance", "deal", "bit", "while", "second", "seconds", "step",
            "steps", "half", "length", "mile", "miles", "centimetre", "centimetres", "cm"}

# words that, next to a feature's name, say its value ("higher velocity", "less speed")
HIGHER = ("high", "higher", "highest", "more", "greater", "increased", "big", "bigger", "large",
          "larger", "wide", "wider", "lots of", "a lot of", "lot of", "a ton of", "tons of",
          "plenty of",
          "too much", "so much", "way more", "much", "excessive", "max", "maximum", "twice",
          "double",
          "good", "great", "nice", "better", "excellent", "decent", "impressive", "reasonable",
          "comfortable", "generous", "healthy", "respectable", "solid", "heavy", "heavier",
          "hefty", "huge", "massive", "enormous", "immense", "tremendous", "significant",
          "considerable", "substantial", "sensible", "acceptable",
          "fine")
LOWER = ("low", "lower", "lowest", "less", "reduced", "small", "smaller", "little", "min",
         "fraction of", "half",
         "minimum", "narrow", "narrower", "tight", "tighter", "bad", "poor", "worse", "terrible",
         "lacking", "modest", "under", "below", "light", "lighter", "zero", "tiny",
         "marginal", "negligible")

# common words the spelling correction must leave alone (it only maps unknown words)
COMMON = tuple("""
super very really extremely totally so pretty kinda sorta quite lot lots little bit
grace place face space case pace base pin
always often sometimes usually rarely constantly whole entire time times start end
first second last next before after during until while when where what why how who
went came made took gave found left right straight through across along around over
under into onto towards toward about above below behind ahead beside between near
think thought feel felt seemed looks looked watched saw see seeing video videos clip
choose chose chosen pick picked option alternative prefer preferred better best
way ways path route line direction corridor room hallway hall area place spot
people person human humans man woman lady guy kid child someone anyone everyone nobody
just even still already also only almost nearly maybe probably definitely clearly
much many more most less least enough too quite rather somewhat slightly few
halted consider considered own owns call calls apart controller controllers hand
either fair step rank ranked kind kinds sort type note notes cost costs lose lost gain
hands arms legs leg knee knees hip hips joint joints link links motor motors spring
frame frames episode episodes rollout rollouts trial trials policy policies benchmark
task tasks goal goals target targets half twice double fraction third quarter
overall roughly nearly exactly clearly mostly mainly fairly noticeably visibly
again air are away bot break butt close closer coat completely constant dog done down easy
efficiency ever expect finish form fully gone hard head heading heel here hey his her hers
hopped impressed land lie main manage mean meter metre moment necessary nicer proper round
saturation say seem seen short side sits slow slower ten three tie top tough trace visible
width mid ish arrives look stalk stalking spring springy bag bags shirt jacket hat coffee
cup shelf table floor ground wall door window street road track lane map screen game
cat horse bird fish mouse monkey baby toddler dad mum mom grandpa uncle aunt teacher student
red blue green yellow black white grey gray dark light bright big small tiny huge tall short
one two four five six seven eight nine twenty hundred thousand once twice
good fine nice bad poor okay great glad sad mad funny silly cute sweet weird strange crazy
real really fake true false sure unsure maybe perhaps likely unlikely obvious obviously
know knew known guess guessed suppose supposed mind minded matter matters mattered
give gives given take takes taken make makes making bring brought keep kept hold held
put puts set sets let lets show shows showed shown tell told ask asked answer try tried
want wanted need needed hope hoped wish wished expect expected watch watching watched
start started starting finish finished finishing begin began begun end ended ending
open opened close closed turn turned turning return returned leave leaving
point points pointed edge middle centre center corner top bottom front back inside outside
hand head foot feet body face eye eyes nose mouth back shoulder shoulders elbow elbows tired
throughout hot hill margin margins bush lean leaning leaned placement
""".split())
