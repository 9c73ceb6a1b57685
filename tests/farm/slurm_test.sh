#!/usr/bin/env bash
# `pixtrace farm` on a real Slurm cluster (issue 14): starts a single-node cluster of its own
# (tests/farm/slurm_cluster.sh: this machine as the only node, CPUs=2, every file in a temp
# dir), submits an 8-frame 48x48 job as 4 render and 4 filter shards, and compares the result
# byte for byte with one `render` + one `filter` process. Then a fault run: render task 1 is
# cancelled (scancel) after its first frame, requeued, its dependents re-armed, and the output
# must still be identical. Installs nothing: skips (exit 77) when slurm-wlm/munge are missing
# or the daemons cannot start here.
#   usage: slurm_test.sh PIXTRACE_BINARY
set -euo pipefail

pixtrace="$(realpath "$1")"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
skip() { echo "SKIP: $*"; exit 77; }
fail() { echo "FAIL: $*"; [ -n "${CLUSTER_DIR:-}" ] && tail -n 5 "$CLUSTER_DIR"/*.log 2>/dev/null; exit 1; }

[ "$(id -u)" -eq 0 ] || skip "starting slurmctld/slurmd needs root"
for program in munged slurmctld slurmd sbatch squeue scontrol scancel sinfo; do
  command -v "$program" >/dev/null || skip "$program is not installed (scripts/install-deps.sh installs slurm-wlm and munge)"
done

work="$(mktemp -d /tmp/pixtrace-slurm-XXXXXX)"
source "$here/slurm_cluster.sh"
trap 'cluster_stop; rm -rf "$work"' EXIT
cluster_start "$work/cluster" || skip "the Slurm daemons did not start here ($(tail -n 1 "$work"/cluster/*.log 2>/dev/null | tail -n 1))"
echo "cluster up: $(sinfo -h -o '%N %c CPUs %t')"

job=(checker --frames 0:8 --width 48 --height 48 --seed 3)
window=4
# The farm renders handles of T/2 by default, as `pixtrace run` does; so does the reference.
"$pixtrace" render "${job[@]}" --handles "$((window / 2))" --quiet --out "$work/single/gbuffer" >/dev/null
"$pixtrace" filter "$work/single/gbuffer" --window "$window" --quiet --out "$work/single/out" >/dev/null

same_bytes() {  # same_bytes EXPECTED_DIR ACTUAL_DIR: every final file present and identical
  local name count=0
  for path in "$1"/frame_* "$1"/coverage_* "$1"/record_* "$1"/manifest.json "$1"/geometry.bin; do
    [ -e "$path" ] || continue
    name="$(basename "$path")"
    cmp -s "$path" "$2/$name" || fail "$2/$name differs from the single-process $1/$name"
    count=$((count + 1))
  done
  [ "$count" -gt 0 ] || fail "nothing to compare in $1"
  [ "$(ls "$2" | grep -c -E '^(frame|coverage|record)_')" -eq "$(ls "$1" | grep -c -E '^(frame|coverage|record)_')" ] ||
    fail "$2 holds other frames than $1"
  echo "  $count files byte-identical: $2"
}

all_completed() {  # every job the cluster ran finished COMPLETED
  local states
  states="$(squeue -h -t all -o '%i %T' | grep -v ' COMPLETED$' || true)"
  [ -z "$states" ] || fail "jobs not completed: $states"
}

# 1. The job as `pixtrace farm --submit` sends it.
start=$(date +%s%N)
"$pixtrace" farm "${job[@]}" --window "$window" --shard 2 --job-dir "$work/job" --submit
cluster_wait_idle 60 || fail "the job did not finish within 60 s: $(squeue -h -o '%i %T %r')"
echo "farm run: $(( ($(date +%s%N) - start) / 1000000 )) ms for 4 render + 4 filter tasks"
all_completed
same_bytes "$work/single/gbuffer" "$work/job/gbuffer"
same_bytes "$work/single/out" "$work/job/out"

# 2. Fault run: render task 1 (frames 2:4) renders frame 2, then waits to be cancelled.
fault="$work/fault"
"$pixtrace" farm "${job[@]}" --window "$window" --shard 2 --job-dir "$fault" >/dev/null
"$pixtrace" farm "${job[@]}" --window "$window" --shard 2 --job-dir "$fault" --dry-run > "$fault/dry-run.txt"
render_line="$(tail -n 1 "$fault/render.sbatch")"
first_frame_only="$(sed 's/--frames "[$]frames"/--frames "${frames%%:*}"/' <<<"$render_line")"
# The test's own hook, before the task's real command: on the first attempt only.
sed -i '$d' "$fault/render.sbatch"
cat >> "$fault/render.sbatch" <<HOOK
if [ "\$task" = 1 ] && [ ! -e "$fault/attempted" ]; then touch "$fault/attempted"; $first_frame_only; sleep 60; fi
$render_line
HOOK
render_id="$(sbatch --parsable "$fault/render.sbatch")"
declare -A dependency
while read -r command; do  # the filter submissions exactly as the dry run prints them
  command="${command//RENDER/$render_id}"
  id="$(eval "$command")"
  dependency[$id]="$(grep -o -- '--dependency=[^ ]*' <<<"$command" | cut -d= -f2)"
done < <(grep '^sbatch' "$fault/dry-run.txt" | tail -n +2)
deadline=$(( $(date +%s) + 30 ))
until [ -e "$fault/gbuffer/record_000002.json" ]; do
  [ "$(date +%s)" -lt "$deadline" ] || fail "render task 1 never finished its first frame"
  sleep 0.2
done
scancel "${render_id}_1"
until squeue -h -t all -o '%i %T' | grep -q "^${render_id}_1 CANCELLED"; do sleep 0.2; done
[ ! -e "$fault/gbuffer/record_000003.json" ] || fail "the cancelled task had already finished"
echo "fault run: render task ${render_id}_1 cancelled with frame 2 of 2:4 done"
task_state() { squeue -h -t all -j "${render_id}_1" -o '%T' 2>/dev/null | head -n 1; }
# slurmd may still hold the cancelled launch's revoked credential: a requeued task launched
# too soon is killed at once ("Job credential revoked") and ends FAILED. Requeue until it
# completes (as an operator would), then re-arm its dependents.
state=""
for attempt in 1 2 3 4 5; do
  scontrol requeue "${render_id}_1"
  scontrol update JobId="${render_id}_1" StartTime=now  # Slurm delays requeued jobs by two minutes
  deadline=$(( $(date +%s) + 30 ))
  until state="$(task_state)"; [ "$state" = COMPLETED ] || [ "$state" = FAILED ] || [ "$state" = CANCELLED ]; do
    [ "$(date +%s)" -lt "$deadline" ] || fail "the requeued task did not finish within 30 s: $state"
    sleep 0.2
  done
  [ "$state" = COMPLETED ] && break
  echo "fault run: the requeued task ended $state (attempt $attempt); requeueing it again"
  sleep 2
done
[ "$state" = COMPLETED ] || fail "the requeued render task never completed: $state"
for id in "${!dependency[@]}"; do  # dependents of a cancelled task wait for ever unless re-armed
  if squeue -h -j "$id" -o '%r' | grep -q DependencyNeverSatisfied; then
    scontrol update JobId="$id" Dependency="${dependency[$id]}"
  fi
done
cluster_wait_idle 60 || fail "the fault run did not finish within 60 s: $(squeue -h -o '%i %T %r')"
grep -q "1 frames already complete, skipped" "$fault/logs/render-1.log" ||
  fail "the requeued task did not resume: $(cat "$fault/logs/render-1.log")"
same_bytes "$work/single/gbuffer" "$fault/gbuffer"
same_bytes "$work/single/out" "$fault/out"
echo "PASS: sharded on Slurm == one process, also after a cancelled and requeued render task"
