#!/usr/bin/env bash
# Stops the Slurm that slurm_up.sh started (by the pids it recorded) and removes its temporary
# directory, keeping its logs beside ENV_FILE (ENV_FILE.logs/) for a look after a failure.
#   slurm_down.sh ENV_FILE
set -uo pipefail
env_file="${1:?usage: slurm_down.sh ENV_FILE}"
[ -f "$env_file" ] || { echo "slurm_down: no $env_file: nothing to stop"; exit 0; }
# shellcheck disable=SC1090
source "$env_file"
run="${KILN_SLURM_RUN:-}"
pid_of() { [ -f "$1" ] && cat "$1"; }
# The pids: recorded when the node came up, else from the pid files (a start that failed half way).
ctld="${KILN_SLURMCTLD_PID:-$(pid_of "$run/slurmctld.pid")}"
slurmd="${KILN_SLURMD_PID:-$(pid_of "$run/slurmd.pid")}"
munged="${KILN_MUNGED_PID:-$(pid_of "$run/munge/munged.pid")}"
# Jobs first (their steps belong to slurmd), then the daemons, munged last (they authenticate
# through it while shutting down).
[ -n "${SLURM_CONF:-}" ] && [ -f "$SLURM_CONF" ] && timeout 10 scancel --quiet --user=root >/dev/null 2>&1
for pid in $slurmd $ctld $munged; do
  [ -n "$pid" ] && kill "$pid" 2>/dev/null
done
for pid in $slurmd $ctld $munged; do
  for _ in $(seq 1 50); do
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  kill -0 "$pid" 2>/dev/null && kill -9 "$pid" 2>/dev/null
done
if [ -n "$run" ] && [ -d "$run" ]; then
  rm -rf "$env_file.logs" && mkdir -p "$env_file.logs"
  cp "$run"/log/* "$run"/munge/munged.log "$env_file.logs/" 2>/dev/null
  rm -rf "$run"
fi
rm -f "$env_file"
echo "slurm_down: stopped (logs in $env_file.logs/)"
exit 0
