#!/usr/bin/env bash
# Records the scores of the offline language rules that docs/language.md's tables quote, into
# experiments/results/language-eval/NAME-COMMIT.json: for each (commit, name, data files) below
# it makes a temporary git worktree at the commit (the rules of that commit), runs
#
#   predilect llm-eval --data DATA --allow-skips --json > NAME-COMMIT.json
#
# there with the data files of this checkout (the sets are only ever added to, so every commit
# scores the same texts), and removes the worktree. Several data files are joined in the order
# given into one temporary DATA file, as "the files joined" in the docs. --allow-skips only
# keeps the exit status 0: a skipped line is still counted as found nothing. Then it writes the
# folder's README.md (each file's command, commit and date). About 30 minutes on a 2-core CPU:
#
#   bash experiments/language_eval_outputs.sh
#
# Arguments record only the files named, each as NAME-COMMIT (the file's name without .json)
# or as a COMMIT (all of that commit's files); the README still lists every file, keeping the
# recording date of those not run again:
#
#   bash experiments/language_eval_outputs.sh dev-k-4dbfdd5 d56e036
#
# Then `python tools/doc_tables.py` rewrites docs/language.md's tables from these files.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
py=${PY:-$root/.venv/bin/python}
out=$root/experiments/results/language-eval
L=experiments/language
mkdir -p "$out"

dev6="blind-dev:blind/dev blind-test:blind/test dev-d:blind/dev-d dev-e:blind/dev-e"
dev6+=" dev-f:blind/dev-f"
own="labelled:labelled fresh:fresh paper-examples:paper_examples"
devg="dev-g:blind/dev-g"
devs() { for x in "$@"; do printf 'dev-%s:blind/dev-%s ' "$x" "$x"; done; }
files() {  # FOLDER LETTER...: the set's part files, comma-separated
  local folder=$1; shift
  local list=""
  for x in "$@"; do list+="${list:+,}$folder/part-$x"; done
  echo "$list"
}
each() {  # FOLDER LETTER...: each part of the set alone
  local folder=$1; shift
  for x in "$@"; do printf '%s ' "$folder-part-$x:$folder/part-$x"; done
}
parts() {  # FOLDER LETTER...: the set joined (named FOLDER), then each part alone
  local folder=$1; shift
  printf '%s ' "$folder:$(files "$folder" "$@")"
  each "$folder" "$@"
}
h1=$(files heldout a b c) h2=$(files heldout-2 d e f) h3=$(files heldout-3 g h i)
h4=$(files heldout-4 j k l) h5=$(files heldout-5 m n o)
h6=$(files heldout-6 p q r s t) h7=$(files heldout-7 u v w x y)
# the five earlier held-out sets joined, and every blind/ file joined (dev, test, dev-d to dev-y)
h15="heldout-1-5:$h1,$h2,$h3,$h4,$h5"
blind="blind-all:blind/dev,blind/test$(for x in d e f g h i j k l m n o p q r s t u v w x y; do
  printf ',blind/dev-%s' "$x"; done)"
after9="$h15 $blind blind-test:blind/test labelled:labelled fresh:fresh"

# COMMIT  NAME:DATA[,DATA...] ...  (DATA: a file under experiments/language, without .jsonl)
runs="
568ce8a blind-dev:blind/dev blind-test:blind/test
189b72a blind-dev:blind/dev blind-test:blind/test
153bba6 $dev6 labelled:labelled
031b7d8 $dev6 labelled:labelled $(parts heldout a b c)
3bfd561 $dev6 $devg $own
f52821b $dev6 $devg $own $(parts heldout a b c)
b58da16 $dev6 $devg $(devs h i j) $own
4dbfdd5 $dev6 $devg $(devs h i j k l) $own $(parts heldout-2 d e f) $(parts heldout a b c)
d56e036 $(parts heldout-2 d e f) $(devs k l)
f2a7eee $dev6 $devg $(devs h i j k l m n o p) $own
add489e $(devs q r s)
a735bd8 $dev6 $devg $(devs h i j k l m n o p q r s) $own $(parts heldout-3 g h i) $(devs t u v)
5c08cab $(devs h i j t u v) $(parts heldout-4 j k l) heldout-3:$h3 heldout-2:$h2
f4d0be7 $(devs w x y)
e19c653 $(devs i j n w x y) $(parts heldout-5 m n o) heldout-4:$h4 heldout-3:$h3
5bbd230 heldout-6:$h6 heldout-7:$h7 $after9
0112b55 heldout-6:$h6 heldout-7:$h7 $(each heldout-6 p q r s t) $(each heldout-7 u v w x y)
31214b0 heldout-6:$h6 heldout-7:$h7 heldout-6-7:$h6,$h7 $after9
"
wanted() {  # NAME COMMIT: whether this run records NAME-COMMIT.json
  [ ${#selected[@]} -eq 0 ] && return 0
  local x
  for x in "${selected[@]}"; do
    if [ "$x" = "$1-$2" ] || [ "$x" = "$2" ]; then return 0; fi
  done
  return 1
}
selected=("$@")
for x in "${selected[@]}"; do  # every argument must name a file or a commit of the list
  found=""
  while read -r commit entries; do
    [ "$x" = "$commit" ] && found=1
    for entry in $entries; do [ "$x" = "${entry%%:*}-$commit" ] && found=1; done
  done <<< "$runs"
  [ -n "$found" ] || { echo "no file or commit $x in the list" >&2; exit 2; }
done
# the recording date of a file not run again: its row's in the README (the README's own
# date where the rows have none)
old=$out/README.md
old_date=""
[ -f "$old" ] && old_date=$(tr '\n' ' ' < "$old" | grep -o 'recorded [0-9]\{4\}-[0-9-]*' \
  | head -1 | cut -d' ' -f2 || true)
today=$(date -u +%Y-%m-%d)

tmp=$(mktemp -d)
wt=""
cleanup() {
  [ -n "$wt" ] && git -C "$root" worktree remove --force "$wt" > /dev/null 2>&1 || true
  rm -rf "$tmp"
}
trap cleanup EXIT
listing=()
while read -r commit entries; do
  [ -z "$commit" ] && continue
  for entry in $entries; do
    name=${entry%%:*}
    files=${entry#*:}
    shown=$files
    [[ $files == *,* ]] && shown="${files//,/ + } (joined)"
    if ! wanted "$name" "$commit"; then
      row=""  # a file the README does not list yet, not recorded: no date
      [ -f "$old" ] && row=$(grep -F "| \`$name-$commit.json\` |" "$old" || true)
      date=-
      [ -n "$row" ] && date=$(echo "$row" | cut -d'|' -f5 | tr -d ' ') && date=${date:-$old_date}
      listing+=("| \`$name-$commit.json\` | $commit | $shown | $date |")
      continue
    fi
    if [ -z "$wt" ]; then
      wt=$tmp/wt-$commit
      git -C "$root" worktree add --detach "$wt" "$commit" > /dev/null 2>&1
      # the worktree's package, not the checkout's, must be the one imported
      (cd "$wt" && PYTHONPATH="$wt" "$py" -c 'import sys, predilect_jax
sys.exit(not predilect_jax.__file__.startswith(sys.argv[1]))' "$wt")
    fi
    data=()
    for f in ${files//,/ }; do data+=("$root/$L/$f.jsonl"); done
    if [ ${#data[@]} -eq 1 ]; then
      arg=${data[0]}
    else
      arg=$tmp/$name.jsonl
      cat "${data[@]}" > "$arg"
    fi
    start=$(date +%s)
    (cd "$wt" && PYTHONPATH="$wt" "$py" -m predilect_jax.cli llm-eval --data "$arg" \
      --allow-skips --json) > "$out/$name-$commit.json"
    echo "$name-$commit.json $(( $(date +%s) - start )) s"
    listing+=("| \`$name-$commit.json\` | $commit | $shown | $today |")
  done
  if [ -n "$wt" ]; then
    git -C "$root" worktree remove --force "$wt"
    wt=""
  fi
done <<< "$runs"

{
  cat <<EOF
# Scores of the offline language rules (raw outputs)

Each \`NAME-COMMIT.json\` is the JSON that \`predilect llm-eval --json\` printed for the rules
of commit COMMIT (offline backend) on one data set of \`experiments/language/\`, recorded on
the date of its row by \`bash experiments/language_eval_outputs.sh\`, which made a git worktree
at the commit and ran there, on this checkout's data files:

    predilect llm-eval --data DATA --allow-skips --json > NAME-COMMIT.json

Where the data column names several files, they were joined in that order into one DATA file.
\`--allow-skips\` only keeps the exit status 0; a skipped line counts as found nothing either
way. A JSON holds the scores over all items and per task (\`per_task\`), the \`counts\`
behind them, the skip reasons and the skipped lines. \`tools/doc_tables_language.py\`
makes docs/language.md's tables from these files (\`python tools/doc_tables.py\`;
\`--check\` compares); the figures its prose quotes from them are checked by
\`tests/test_doc_tables_language.py\`.

The commits are the ones docs/language.md names. Four of them changed no rule: 153bba6 has the
rules of 189b72a (moved between modules), 3bfd561 those of 031b7d8, b58da16 those of f52821b
and 5bbd230 those of e19c653; where both commits of a pair scored the same data, their files
are the same bytes. \`heldout-1-5\` is the five earlier held-out sets joined (1,200 texts) and
\`blind-all\` every file of \`blind/\` joined (2,020 texts), as the ninth round's figures in
docs/language.md count them.

| file | rules (commit) | data (\`experiments/language/\`, \`.jsonl\`) | recorded |
|---|---|---|---|
EOF
  printf '%s\n' "${listing[@]}"
} > "$out/README.md"
