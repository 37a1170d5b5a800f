#!/usr/bin/env bash
# tools/slurm/submit.sh: the nightly suite as a Slurm job array (README "CI recipes").
#
#   tools/slurm/submit.sh --shards N --work DIR [options] [--] SCENES...
#
# submits one job array of N tasks, task I running `crosslight validate SCENES --shard I/N
# --out DIR/shard-I`, and one merge job that waits for every task (--dependency=afterany:, so a
# shard with failures is still merged; a shard that wrote no report makes the merge exit 2)
# and writes one report, JUnit file and history run: `crosslight merge DIR/shard-* --out REPORT`.
# References come from --cache, which must be on storage every node sees (the cache is safe for
# concurrent writers: each writes its own temporary and renames it in whole). Prints the two job
# ids; with --wait it waits for the merge job and exits with the merge's exit code (0 pass,
# 1 a failure, 2 bad input or a shard without a report, 3 an external tool failed).
#
# Options:
#   --shards N        array tasks (1..1000)
#   --work DIR        shard reports and job logs (shared storage; created)
#   --out REPORT      merged report folder (default: DIR/report)
#   --history FILE    SQLite history: read by the shards to balance them by recorded run
#                     times, appended to by the merge (default: DIR/history.sqlite)
#   --junit FILE      also write the merged JUnit XML here
#   --cache DIR       the reference cache (default: DIR/cache)
#   --quality Q       ci | full (default ci)
#   --crosslight BIN  the crosslight binary every node runs (default: crosslight on PATH)
#   --sbatch ARG      one more argument for both sbatch calls (repeatable: --sbatch
#                     --partition=gpu --sbatch --time=01:00:00)
#   --wait            wait for the merge job; exit with its exit code
set -euo pipefail

die() { echo "submit.sh: $*" >&2; exit 2; }

shards="" work="" out="" history="" junit="" cache="" quality=ci bin=crosslight wait=0
sbatch_args=()
scenes=()
while [ $# -gt 0 ]; do
  case "$1" in
    --shards) shards="${2:?--shards needs N}"; shift 2 ;;
    --work) work="${2:?--work needs DIR}"; shift 2 ;;
    --out) out="${2:?--out needs REPORT}"; shift 2 ;;
    --history) history="${2:?--history needs FILE}"; shift 2 ;;
    --junit) junit="${2:?--junit needs FILE}"; shift 2 ;;
    --cache) cache="${2:?--cache needs DIR}"; shift 2 ;;
    --quality) quality="${2:?--quality needs ci or full}"; shift 2 ;;
    --crosslight) bin="${2:?--crosslight needs BIN}"; shift 2 ;;
    --sbatch) sbatch_args+=("${2:?--sbatch needs ARG}"); shift 2 ;;
    --wait) wait=1; shift ;;
    --) shift; scenes+=("$@"); break ;;
    -*) die "unknown option $1" ;;
    *) scenes+=("$1"); shift ;;
  esac
done
if ! [[ "$shards" =~ ^[0-9]{1,4}$ ]] || [ "$shards" -lt 1 ] || [ "$shards" -gt 1000 ]; then
  die "--shards must be a number in 1..1000 (crosslight's shard limit), got '$shards'"
fi
[ -n "$work" ] || die "--work DIR is required (shared storage for shard reports and logs)"
[ ${#scenes[@]} -gt 0 ] || die "no scene files or folders given"
case "$quality" in ci | full) ;; *) die "--quality must be ci or full, got '$quality'" ;; esac
command -v sbatch >/dev/null || die "sbatch not found: is this a Slurm submit host?"
mkdir -p "$work"
work="$(cd "$work" && pwd)" # the jobs may start in another folder
out="${out:-$work/report}" history="${history:-$work/history.sqlite}" cache="${cache:-$work/cache}"
abs() { case "$1" in /*) printf '%s' "$1" ;; *) printf '%s/%s' "$PWD" "$1" ;; esac; }
out="$(abs "$out")" history="$(abs "$history")" cache="$(abs "$cache")"
[ -z "$junit" ] || junit="$(abs "$junit")"
case "$bin" in */*) bin="$(abs "$bin")" ;; esac
quoted_scenes=""
for s in "${scenes[@]}"; do quoted_scenes+=" $(printf '%q' "$(abs "$s")")"; done

# Task I: its shard. SLURM_ARRAY_TASK_ID is expanded by the task's shell, not here.
shard_cmd="$(printf '%q --cache %q validate' "$bin" "$cache")${quoted_scenes}"
shard_cmd+=" --quality $quality --history $(printf '%q' "$history") --no-progress"
shard_cmd+=" --shard \${SLURM_ARRAY_TASK_ID}/$shards --out $(printf '%q' "$work")/shard-\${SLURM_ARRAY_TASK_ID}"
array_id="$(sbatch --parsable "${sbatch_args[@]}" --job-name=crosslight-shard \
  --array="1-$shards" --output="$work/shard-%a.log" --wrap="$shard_cmd")"
array_id="${array_id%%;*}" # --parsable prints ID or ID;CLUSTER

merge_cmd="$(printf '%q merge' "$bin")"
for i in $(seq 1 "$shards"); do merge_cmd+=" $(printf '%q' "$work/shard-$i")"; done
merge_cmd+=" --out $(printf '%q' "$out") --history $(printf '%q' "$history")"
[ -z "$junit" ] || merge_cmd+=" --junit $(printf '%q' "$junit")"
merge_args=(--parsable "${sbatch_args[@]}" --job-name=crosslight-merge
  --dependency="afterany:$array_id" --output="$work/merge.log" --wrap="$merge_cmd")
if [ "$wait" -eq 0 ]; then
  merge_id="$(sbatch "${merge_args[@]}")"
  echo "shards: job array ${array_id} (logs $work/shard-I.log); merge: job ${merge_id%%;*} -> $out"
  exit 0
fi
echo "shards: job array ${array_id} (logs $work/shard-I.log); merge: waiting -> $out" >&2
# sbatch --wait exits with the job's exit code once it ends.
rc=0
sbatch --wait "${merge_args[@]}" >/dev/null || rc=$?
exit "$rc"
