#!/usr/bin/env bash
# The installed stack runs from its units' own command lines, as the ddpgfd user, on one host:
#   tests/deploy/units_run_test.sh BUILD_DIR
# Inside a private network namespace (tests/support/netns_run) and mount namespace: /etc,
# /var/lib and /usr/local are overlays over the host's (thrown away at the end), /run/systemd
# and /proc/sys are hidden / read-only, so deploy/install runs as on a real host (no DESTDIR:
# the user from systemd-sysusers, real owners) without touching this one. Then every service
# unit's ExecStart= (%i, %S expanded) runs with the unit's User=, StateDirectory= (made as
# systemd makes it), NoNewPrivileges and, where this host allows raising them, its
# LimitRTPRIO/LimitMEMLOCK, and a NOTIFY_SOCKET (+ WATCHDOG_USEC) for a Type=notify unit;
# checks: each comes up and serves (its log says so), sends READY=1 from its main process
# (NotifyAccess=main) and, at WatchdogSec=2s, WATCHDOG=1; none dies; each stops cleanly on
# SIGTERM (exit 0, STOPPING=1) and leaves its state in /var/lib/ddpgfd.
# With strace installed, each program also runs under it: every syscall inside the units'
# SystemCallFilter=@system-service, every socket family inside RestrictAddressFamilies=, no
# writable+executable memory (MemoryDenyWriteExecute=yes) -- the hardening does not fight them.
set -euo pipefail
build="$(cd "${1:?usage: units_run_test.sh BUILD_DIR}" && pwd)"
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
# shellcheck source=tests/deploy/unit_lib.sh
source "$repo/tests/deploy/unit_lib.sh"

if [[ "${DDPGFD_IN_MOUNTNS:-}" != 1 ]]; then
  [[ $(id -u) -eq 0 ]] || { echo "units_run_test: needs root; skipped"; exit 77; }
  exec "$repo/tests/support/netns_run" unshare --mount -- env DDPGFD_IN_MOUNTNS=1 "${BASH_SOURCE[0]}" "$build"
fi

scratch="$(mktemp -d /tmp/ddpgfd-units-run.XXXXXX)"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -KILL $(pgrep -P "$p") "$p" 2> /dev/null || true; done
  wait 2> /dev/null || true
  umount -l /etc /var/lib /usr/local 2> /dev/null || true
  rm -rf "$scratch"
}
trap cleanup EXIT
failures=0
check() { if eval "$2"; then echo "ok    $1"; else echo "FAIL  $1"; failures=$((failures + 1)); fi; }

overlay_system "$scratch"
unset CYCLONEDDS_URI                                            # the configs say which

# A real install (as root, no DESTDIR), twice.
"$repo/deploy/install" --build-dir "$build" --role all > "$scratch/install1.log"
"$repo/deploy/install" --build-dir "$build" --role all > "$scratch/install2.log"
check "deploy/install --role all, twice: the second is up to date" "grep -q 'up to date' '$scratch/install2.log'"
check "the system user ddpgfd exists (systemd-sysusers)" "getent passwd ddpgfd > /dev/null"
check "robot.keys: 0600, ddpgfd's" "[[ \$(stat -c %a:%U /etc/ddpgfd/robot.keys) == 600:ddpgfd ]]"
check "dds-security/learner/key.pem: 0600, ddpgfd's" "[[ \$(stat -c %a:%U /etc/ddpgfd/dds-security/learner/key.pem) == 600:ddpgfd ]]"

# What the operator supplies (docs/OPERATIONS.md): demonstrations and the normaliser.
ddpgfd=/usr/local/bin/ddpgfd
"$ddpgfd" demos --task peg --count 3 --seed 7 --out /var/lib/ddpgfd/inputs/demos.lcmlog > /dev/null
"$ddpgfd" normalizer --task peg --out /var/lib/ddpgfd/inputs/normalizer.nn > /dev/null

units=(ddpgfd-replay.service ddpgfd-learner.service ddpgfd-actor@0.service ddpgfd-actor@1.service
       ddpgfd-evaluator.service ddpgfd-mirror.service ddpgfd-driver.service ddpgfd-safety.service
       ddpgfd-robot-actor.service)
can_raise_limits=0
prlimit --pid $$ --rtprio=80:80 2> /dev/null && can_raise_limits=1
# The manager's end of the notify protocol, for one unit: "PID MESSAGE" per line received
# (the sender's pid from SCM_CREDENTIALS: NotifyAccess=main takes only the main process's).
notify_listener() {  # notify_listener SOCKET OUT; sets $pid
  python3 - "$1" "$2" << 'PY' &
import os, socket, struct, sys
path, out = sys.argv[1], sys.argv[2]
s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
s.bind(path)
os.chmod(path, 0o777)
s.setsockopt(socket.SOL_SOCKET, socket.SO_PASSCRED, 1)
with open(out, "a", buffering=1) as f:
    while True:
        msg, anc, _, _ = s.recvmsg(4096, socket.CMSG_SPACE(12))
        pid = next((struct.unpack("3i", d)[0] for level, kind, d in anc
                    if level == socket.SOL_SOCKET and kind == socket.SCM_CREDENTIALS), -1)
        for line in msg.decode(errors="replace").splitlines():
            f.write(f"{pid} {line}\n")
PY
  pid=$!
}
seconds_us() {  # "30s" / "2s" / "1min" -> microseconds
  case "$1" in
    *min) echo $((${1%min} * 60000000)) ;;
    *ms) echo $((${1%ms} * 1000)) ;;
    *s) echo $((${1%s} * 1000000)) ;;
    *) echo $(($1 * 1000000)) ;;
  esac
}
chmod 711 "$scratch"
install -d -m 755 "$scratch/notify"
notify=0          # run_unit gives the unit a NOTIFY_SOCKET (and WATCHDOG_USEC) when set
run_unit() {  # run_unit UNIT LOG [WRAPPER...]: starts it as systemd would (near enough); sets $pid
  local unit="$1" log="$2"
  shift 2
  local state user cmd limits=() notify_env=()
  if ((notify)) && [[ "$(key "$unit" Type)" == notify ]]; then
    notify_listener "$scratch/notify/$unit.sock" "$scratch/notify/$unit.messages"
    pids+=("$pid")
    while [[ ! -S "$scratch/notify/$unit.sock" ]]; do sleep 0.1; done
    notify_env=("NOTIFY_SOCKET=$scratch/notify/$unit.sock" "WATCHDOG_USEC=$(seconds_us "$(key "$unit" WatchdogSec)")")
  fi
  state="$(key "$unit" StateDirectory)"
  user="$(key "$unit" User)"
  if [[ -n "$state" ]]; then
    install -d -m "$(key "$unit" StateDirectoryMode)" -o "$user" -g "$user" "/var/lib/$state"
  fi
  read -r -a cmd <<< "$(command_of "$unit")"
  if [[ -n "$(key "$unit" LimitRTPRIO)" ]]; then
    if ((can_raise_limits)); then
      limits=(prlimit "--rtprio=$(key "$unit" LimitRTPRIO)" "--memlock=$(key "$unit" LimitMEMLOCK | sed s/infinity/unlimited/)" --)
    else
      # This host does not let even root raise RLIMIT_RTPRIO (no CAP_SYS_RESOURCE), and
      # as root the key file (owned by ddpgfd) is refused: as ddpgfd, not real-time.
      local program="${cmd[0]##*/ddpgfd-}"
      cmd+=("--$program.require_realtime" false)
    fi
  fi
  user_wrap=(setpriv "--reuid=$user" "--regid=$user" --clear-groups --no-new-privs --)
  (cd / && exec env "${notify_env[@]}" "$@" "${limits[@]}" "${user_wrap[@]}" "${cmd[@]}") > "$log" 2>&1 &
  pid=$!
}
((can_raise_limits)) || echo "note  this host cannot raise RLIMIT_RTPRIO (no CAP_SYS_RESOURCE): driver and gate run without real time"

# 1. The stack, as the units run it, each Type=notify one with the manager's socket.
declare -A pid_of
notify=1
for u in "${units[@]}"; do
  run_unit "$u" "$scratch/$u.log"
  pid_of[$u]=$pid
  pids+=("$pid")
  [[ "$u" == ddpgfd-replay.service || "$u" == ddpgfd-driver.service ]] && sleep 2
done
declare -A marker=(
  [ddpgfd-replay.service]="serving: "
  [ddpgfd-learner.service]="pre-training done"
  [ddpgfd-actor@0.service]="acting with weights version"
  [ddpgfd-actor@1.service]="acting with weights version"
  [ddpgfd-evaluator.service]="acting with weights version"
  [ddpgfd-mirror.service]="mirroring "
  [ddpgfd-driver.service]="driving: backend mujoco_twin"
  [ddpgfd-safety.service]="$( ((can_raise_limits)) && echo 'realtime=true' || echo 'safety gate: session')"
  [ddpgfd-robot-actor.service]="acting with weights version"
)
deadline=$((SECONDS + 90))
for u in "${units[@]}"; do
  while ! grep -q "${marker[$u]}" "$scratch/$u.log" && kill -0 "${pid_of[$u]}" 2> /dev/null && ((SECONDS < deadline)); do
    sleep 1
  done
  check "$u: runs from its unit's command line and serves ('${marker[$u]}')" "grep -q '${marker[$u]}' '$scratch/$u.log'"
done
sleep 3
for u in "${units[@]}"; do
  check "$u: still running" "kill -0 ${pid_of[$u]} 2> /dev/null"
done
for u in "${units[@]}"; do
  [[ "$(key "$u" Type)" == notify ]] || continue
  messages="$scratch/notify/$u.messages"
  check "$u: READY=1 from its main process (Type=notify, NotifyAccess=main)" \
    "grep -q '^${pid_of[$u]} READY=1\$' '$messages' && ! grep -qv '^${pid_of[$u]} ' '$messages'"
  if (($(seconds_us "$(key "$u" WatchdogSec)") <= 2000000)); then
    check "$u: WATCHDOG=1 arrives (WatchdogSec=$(key "$u" WatchdogSec))" "grep -q '^${pid_of[$u]} WATCHDOG=1\$' '$messages'"
  fi
done
# Stop in the units' reverse order, as systemctl stop ddpgfd-robot.target / ddpgfd-training.target would.
for ((i = ${#units[@]} - 1; i >= 0; i--)); do
  u="${units[$i]}"
  kill -TERM "${pid_of[$u]}" 2> /dev/null || true
  rc=0
  wait "${pid_of[$u]}" || rc=$?
  check "$u: SIGTERM stops it cleanly (exit $rc)" "((rc == 0))"
done
for u in "${units[@]}"; do
  [[ "$(key "$u" Type)" == notify ]] || continue
  check "$u: STOPPING=1 when stopped" "grep -q '^${pid_of[$u]} STOPPING=1\$' '$scratch/notify/$u.messages'"
done
for p in "${pids[@]}"; do kill "$p" 2> /dev/null || true; done   # the listeners
pids=()
notify=0
check "the replay server's log is in its state directory" "[[ -s /var/lib/ddpgfd/replay/transitions.lcmlog ]]"
check "the learner's checkpoint and policy are in its state directory" \
  "[[ -s /var/lib/ddpgfd/learner/checkpoints/latest.json && -s /var/lib/ddpgfd/learner/policy.nn ]]"
check "actor 0's summary is in its state directory" "[[ -s /var/lib/ddpgfd/actors/actor-0.json ]]"
check "state belongs to ddpgfd" "[[ \$(stat -c %U /var/lib/ddpgfd/learner/policy.nn) == ddpgfd ]]"
for u in "${units[@]}"; do
  if grep -E -q "critical|Permission denied" "$scratch/$u.log"; then
    echo "      $u: $(grep -E 'critical|Permission denied' "$scratch/$u.log" | head -2)"
  fi
done

# 2. The hardening does not fight them: their syscalls, socket families and memory under strace.
if command -v strace > /dev/null; then
  allowed="$scratch/allowed-syscalls"
  groups="$(systemd-analyze syscall-filter @system-service | sed 's/^ *//' | grep '^@')"
  { systemd-analyze syscall-filter @system-service
    for g in $groups; do systemd-analyze syscall-filter "$g"; done; } |
    sed 's/^ *//' | grep -v -e '^[@#]' -e '^$' | sort -u > "$allowed"
  for u in "${units[@]}"; do
    [[ "$u" == ddpgfd-actor@1.service ]] && continue
    check "$u: SystemCallFilter=@system-service" "[[ '$(key "$u" SystemCallFilter)' == @system-service ]]"
    run_unit "$u" "$scratch/$u.strace.log" strace -f -qq -o "$scratch/$u.trace"
    pid_of[$u]=$pid
    pids+=("$pid")
    [[ "$u" == ddpgfd-replay.service || "$u" == ddpgfd-driver.service ]] && sleep 2
  done
  sleep 12
  for ((i = ${#units[@]} - 1; i >= 0; i--)); do
    u="${units[$i]}"
    [[ "$u" == ddpgfd-actor@1.service ]] && continue
    # The program itself (strace's child: prlimit and setpriv exec into it); strace ends with it.
    kill -TERM $(pgrep -P "${pid_of[$u]}") 2> /dev/null || true
    wait "${pid_of[$u]}" 2> /dev/null || true
  done
  pids=()
  for u in "${units[@]}"; do
    [[ "$u" == ddpgfd-actor@1.service ]] && continue
    trace="$scratch/$u.trace"
    # The program's own syscalls (after execve of it; the wrappers' come before).
    awk '/execve\("\/usr\/local\/bin\/ddpgfd/ { on = 1 } on' "$trace" > "$trace.program"
    trace="$trace.program"
    sed -E 's/^[0-9]+ +//' "$trace" | grep -oE '^[a-z_0-9]+\(' | tr -d '(' | sort -u > "$trace.syscalls"
    outside="$(comm -23 "$trace.syscalls" "$allowed" | tr '\n' ' ')"
    check "$u: every syscall inside @system-service${outside:+ (outside: $outside)}" "[[ -z '$outside' ]]"
    families="$(grep -oE 'socket\(AF_[A-Z0-9]+' "$trace" | sed 's/socket(//' | sort -u | tr '\n' ' ')"
    extra=""
    for f in $families; do [[ " $(key "$u" RestrictAddressFamilies) " == *" $f "* ]] || extra+="$f "; done
    check "$u: socket families ${families}inside RestrictAddressFamilies=" "[[ -z '$extra' ]]"
    wx="$(grep -cE 'mmap\([^)]*PROT_WRITE\|PROT_EXEC|mprotect\([^)]*PROT_EXEC|pkey_mprotect\([^)]*PROT_EXEC' "$trace" || true)"
    check "$u: no writable+executable memory (MemoryDenyWriteExecute=yes; $wx attempts)" "((wx == 0))"
  done
else
  echo "note  strace is not installed: the syscall / socket family / W+X checks did not run (scripts/setup installs it)"
fi

if ((failures)); then
  echo "$failures failure(s); logs:"
  for f in "$scratch"/*.log; do echo "--- $f"; tail -5 "$f"; done
  exit 1
fi
echo "all passed"
