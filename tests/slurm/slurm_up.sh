#!/usr/bin/env bash
# Starts a one-node Slurm on this machine for the farm tests: munged, slurmctld and slurmd, as
# root, everything under a fresh temporary directory, on two free ports.
#   slurm_up.sh ENV_FILE     writes ENV_FILE (sourced by the tests and by slurm_down.sh):
#                            SLURM_CONF, KILN_SLURM_RUN (the temporary directory), the pids.
# Exits 1 with the reason when Slurm cannot start (not root, packages missing, a daemon that
# does not come up); its logs are printed then.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
env_file="${1:?usage: slurm_up.sh ENV_FILE}"
fail() { echo "slurm_up: $*" >&2; exit 1; }

[ "$(id -u)" -eq 0 ] || fail "must run as root (slurmd runs jobs as their user and needs root); run the rest with: ctest -LE slurm"
for tool in munged slurmctld slurmd sbatch scontrol squeue scancel sinfo; do
  command -v "$tool" >/dev/null 2>&1 ||
    fail "$tool not found: install slurm-wlm and munge (scripts/install-deps.sh); run the rest with: ctest -LE slurm"
done

# A previous run of this build that was not stopped (a killed ctest): stop it first.
[ -f "$env_file" ] && bash "$here/slurm_down.sh" "$env_file" || true

run="$(mktemp -d /tmp/kiln-slurm.XXXXXX)"
chmod 700 "$run"
mkdir -p "$run/munge" "$run/state" "$run/spool" "$run/log"
chmod 700 "$run/munge"
{
  echo "export KILN_SLURM_RUN=$run"
  echo "export SLURM_CONF=$run/slurm.conf"
} > "$env_file"

show_logs() {
  for f in "$run"/log/*.log "$run"/munge/munged.log; do
    [ -f "$f" ] && { echo "--- $f" >&2; tail -n 30 "$f" >&2; }
  done
  return 0
}

# munge: a private key and socket (the system's munged, if any, is left alone). --force: munged
# refuses to run as root without it.
head -c 1024 /dev/urandom > "$run/munge/munge.key"
chmod 400 "$run/munge/munge.key"
munged --force --socket="$run/munge/munge.socket" --key-file="$run/munge/munge.key" \
  --pid-file="$run/munge/munged.pid" --log-file="$run/munge/munged.log" --seed-file="$run/munge/munged.seed" \
  </dev/null >/dev/null 2>&1 || { show_logs; fail "munged did not start"; }
echo "export KILN_MUNGED_PID=$(cat "$run/munge/munged.pid")" >> "$env_file"

# Two free TCP ports on the loopback (the kernel picks them; a race with another program taking
# one in between is reported by slurmctld/slurmd failing to bind).
read -r ctld_port slurmd_port < <(python3 -c '
import socket
socks = [socket.socket() for _ in range(2)]
for s in socks: s.bind(("127.0.0.1", 0))
print(*[s.getsockname()[1] for s in socks])')

host="$(hostname -s)"
# RealMemory as slurmd measures it, so the node is not drained for having less than configured.
memory="$(slurmd -C | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p')"
[ -n "$memory" ] || fail "slurmd -C did not report RealMemory"
sed -e "s|@CLUSTER@|kiln$$|" -e "s|@HOST@|$host|g" -e "s|@NODE@|kiln1|g" -e "s|@RUN@|$run|g" \
    -e "s|@CTLD_PORT@|$ctld_port|" -e "s|@SLURMD_PORT@|$slurmd_port|" -e "s|@MEMORY@|$memory|" \
    "$here/slurm.conf.in" > "$run/slurm.conf"
export SLURM_CONF="$run/slurm.conf"

# -c: a cold start (no saved state). setsid and closed stdio: ctest waits for every process that
# holds the test's output pipe, so the daemons must not inherit it.
setsid slurmctld -c </dev/null >>"$run/log/slurmctld.out" 2>&1 || { show_logs; fail "slurmctld did not start"; }
setsid slurmd -N kiln1 </dev/null >>"$run/log/slurmd.out" 2>&1 || { show_logs; fail "slurmd did not start"; }

# Up when the node is idle (30 s at most).
for _ in $(seq 1 60); do
  state="$(sinfo -h -n kiln1 -o %t 2>/dev/null || true)"
  if [ "$state" = "idle" ]; then
    echo "export KILN_SLURMCTLD_PID=$(cat "$run/slurmctld.pid")" >> "$env_file"
    echo "export KILN_SLURMD_PID=$(cat "$run/slurmd.pid")" >> "$env_file"
    echo "slurm_up: one-node Slurm up in $run (SLURM_CONF=$SLURM_CONF, ports $ctld_port/$slurmd_port, ${memory} MB)"
    exit 0
  fi
  sleep 0.5
done
show_logs
fail "the node did not become idle within 30 s (state: ${state:-none})"
