#!/usr/bin/env bash
# Three hosts on one machine, run from the installed units' own command lines:
# a learning host (ddpgfd-replay, ddpgfd-learner) and two actor hosts
# (ddpgfd-actor@0,1 and @2,3), network namespaces joined by veth pairs on a
# bridge in the learning host (a switch). deploy/install --role all installs
# into overlays of /etc, /var/lib and /usr/local (thrown away at the end); each
# host's /etc/ddpgfd/cyclonedds.xml is the installed one, edited as
# docs/OPERATIONS.md says for a network without multicast (the host's
# interface, every host a peer); every unit's ExecStart= runs as its User=.
# LCM (ttl=1, as common.toml ships it) and Cyclone DDS stay on the veth
# links: there is no route out of the namespaces.
# Checks: training proceeds across the links (the actors act on the learner's
# weights, the learner updates on their data); then actor host A is cut off
# (its link down) for longer than a DDS lease and comes back: host B's actors
# never wait on it (they step on through the outage), A's actors resume, and
# when all stop every batch each actor sent was stored exactly once (the
# replay server's count equals the actors' own, none left unacknowledged).
#   tests/integration/three_host_test.sh BUILD_DIR
set -euo pipefail
build="$(cd "${1:?usage: three_host_test.sh BUILD_DIR}" && pwd)"
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
# shellcheck source=tests/deploy/unit_lib.sh
source "$repo/tests/deploy/unit_lib.sh"

if [[ "${DDPGFD_IN_MOUNTNS:-}" != 1 ]]; then
  [[ $(id -u) -eq 0 ]] || { echo "three_host_test: needs root (namespaces, overlays); skipped"; exit 77; }
  exec unshare --mount -- env DDPGFD_IN_MOUNTNS=1 "${BASH_SOURCE[0]}" "$build"
fi

id=$$
ns_l="ddpgfd-l-$id" ns_a="ddpgfd-a-$id" ns_b="ddpgfd-b-$id"
scratch="$(mktemp -d /tmp/ddpgfd-three-host.XXXXXX)"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -KILL $(pgrep -P "$p") "$p" 2> /dev/null || true; done
  wait 2> /dev/null || true
  for ns in "$ns_l" "$ns_a" "$ns_b"; do ip netns del "$ns" 2> /dev/null || true; done
  umount -l /etc /var/lib /usr/local 2> /dev/null || true
  [[ "${keep:-0}" == 1 ]] && echo "logs kept in $scratch" && return
  rm -rf "$scratch"
}
trap cleanup EXIT
fail() { echo "three_host_test: FAIL: $*" >&2; keep=1; for f in "$scratch"/*.log; do echo "--- $f"; tail -4 "$f"; done; exit 1; }

overlay_system "$scratch"
unset CYCLONEDDS_URI  # the configs say which

# The network: a bridge (the switch) in the learning host, a veth pair to each actor host.
ip netns add "$ns_l"
ip -n "$ns_l" link set lo up
ip -n "$ns_l" link add br0 type bridge
ip -n "$ns_l" addr add 10.78.0.1/24 dev br0
ip -n "$ns_l" link set br0 up multicast on
ip -n "$ns_l" route add 224.0.0.0/4 dev br0
declare -A addr=([a]=10.78.0.2 [b]=10.78.0.3) ns_of=([l]="$ns_l" [a]="$ns_a" [b]="$ns_b") dev_of=([l]=br0)
for h in a b; do
  ns="${ns_of[$h]}"
  ip netns add "$ns"
  ip link add "h$h$id" type veth peer name "s$h$id"
  ip link set "h$h$id" netns "$ns"
  ip link set "s$h$id" netns "$ns_l"
  ip -n "$ns_l" link set "s$h$id" master br0 up
  ip -n "$ns" link set lo up
  ip -n "$ns" addr add "${addr[$h]}/24" dev "h$h$id"
  ip -n "$ns" link set "h$h$id" up multicast on
  ip -n "$ns" route add 224.0.0.0/4 dev "h$h$id"
  dev_of[$h]="h$h$id"
done

# A real install (as root, no DESTDIR) of every role; what the operator supplies.
"$repo/deploy/install" --build-dir "$build" --role all > "$scratch/install.log"
/usr/local/bin/ddpgfd demos --task peg --count 10 --seed 7 --out /var/lib/ddpgfd/inputs/demos.lcmlog > /dev/null
/usr/local/bin/ddpgfd normalizer --task peg --out /var/lib/ddpgfd/inputs/normalizer.nn > /dev/null
# Each host's copy of the installed Cyclone XML, edited per docs/OPERATIONS.md:
# its interface, multicast off, every host a peer.
for h in l a b; do
  sed -e "s|<NetworkInterface autodetermine=\"true\"/>|<NetworkInterface name=\"${dev_of[$h]}\"/>|" \
      -e "s|</General>|  <AllowMulticast>false</AllowMulticast>\n    </General>|" \
      -e "s|</Discovery>|  <Peers><Peer address=\"10.78.0.1\"/><Peer address=\"10.78.0.2\"/><Peer address=\"10.78.0.3\"/></Peers>\n    </Discovery>|" \
      /etc/ddpgfd/cyclonedds.xml > "$scratch/cyclonedds-$h.xml"
  chmod 644 "$scratch/cyclonedds-$h.xml"
  grep -q "name=\"${dev_of[$h]}\"" "$scratch/cyclonedds-$h.xml" || fail "could not edit the installed cyclonedds.xml"
done
chmod 711 "$scratch"

# run_on HOST UNIT: the unit's ExecStart= in HOST's namespace, with HOST's
# /etc/ddpgfd/cyclonedds.xml, as the unit's User= in its StateDirectory=; sets $pid.
run_on() {
  local host="$1" unit="$2" user state cmd
  user="$(key "$unit" User)"
  state="$(key "$unit" StateDirectory)"
  [[ -n "$state" ]] && install -d -m "$(key "$unit" StateDirectoryMode)" -o "$user" -g "$user" "/var/lib/$state"
  read -r -a cmd <<< "$(command_of "$unit")"
  ip netns exec "${ns_of[$host]}" unshare --mount -- sh -c \
    'mount --bind "$0" /etc/ddpgfd/cyclonedds.xml && cd / && exec "$@"' "$scratch/cyclonedds-$host.xml" \
    setpriv "--reuid=$user" "--regid=$user" --clear-groups --no-new-privs -- "${cmd[@]}" > "$scratch/$unit.log" 2>&1 &
  pid=$!
  pids+=("$pid")
}
declare -A pid_of
run_on l ddpgfd-replay.service; pid_of[replay]=$pid
sleep 2
run_on l ddpgfd-learner.service; pid_of[learner]=$pid
actors_a=(0 1) actors_b=(2 3)
for i in "${actors_a[@]}"; do run_on a "ddpgfd-actor@$i.service"; pid_of[$i]=$pid; done
for i in "${actors_b[@]}"; do run_on b "ddpgfd-actor@$i.service"; pid_of[$i]=$pid; done

steps_of() {  # steps_of ID: the actor's env steps from its summary file (0 before the first)
  python3 -c 'import json,sys
try: print(json.load(open(sys.argv[1]))["env_steps"])
except Exception: print(0)' "/var/lib/ddpgfd/actors/actor-$1.json"
}
# 1. Training proceeds across the links.
deadline=$((SECONDS + 150))
for i in 0 1 2 3; do
  while ! grep -q "acting with weights version" "$scratch/ddpgfd-actor@$i.service.log" && ((SECONDS < deadline)); do
    kill -0 "${pid_of[$i]}" 2> /dev/null || fail "actor $i ended"
    sleep 1
  done
  grep -q "acting with weights version" "$scratch/ddpgfd-actor@$i.service.log" || fail "actor $i never got the learner's weights across the link"
done
sleep 15
declare -A before
for i in 0 1 2 3; do before[$i]=$(steps_of "$i"); done
sleep 15
declare -A at_cut
for i in 0 1 2 3; do at_cut[$i]=$(steps_of "$i"); done
b_rate_before=$(( (at_cut[2] + at_cut[3] - before[2] - before[3]) ))
echo "before the cut (15 s): actors 0..3 at ${at_cut[0]} ${at_cut[1]} ${at_cut[2]} ${at_cut[3]} steps; host B made $b_rate_before"
((b_rate_before > 0)) || fail "host B's actors do not step"

# 2. Host A cut off for 20 s (Cyclone's participant lease is 10 s: the learning host forgets it).
ip -n "$ns_a" link set "${dev_of[a]}" down
sleep 20
declare -A after_cut
for i in 0 1 2 3; do after_cut[$i]=$(steps_of "$i"); done
ip -n "$ns_a" link set "${dev_of[a]}" up
ip -n "$ns_a" route add 224.0.0.0/4 dev "${dev_of[a]}" 2> /dev/null || true
b_during=$(( after_cut[2] + after_cut[3] - at_cut[2] - at_cut[3] ))
a_during=$(( after_cut[0] + after_cut[1] - at_cut[0] - at_cut[1] ))
echo "during the cut (20 s): host A made $a_during steps, host B $b_during (before: $b_rate_before in 15 s)"
# B never waits on A: it steps on through the outage at least at half its rate before it.
(( b_during * 15 >= b_rate_before * 20 / 2 )) || fail "host B slowed down while host A was away ($b_during in 20 s vs $b_rate_before in 15 s)"

# 3. A comes back and its actors step again.
deadline=$((SECONDS + 90))
while ((SECONDS < deadline)); do
  (( $(steps_of 0) > after_cut[0] + 20 && $(steps_of 1) > after_cut[1] + 20 )) && break
  sleep 2
done
(( $(steps_of 0) > after_cut[0] + 20 && $(steps_of 1) > after_cut[1] + 20 )) || fail "host A's actors did not resume after the link came back"
for i in 0 1; do
  grep -q "resending" "$scratch/ddpgfd-actor@$i.service.log" && echo "actor $i resent its unacknowledged batches after the outage"
done

# 4. Stop (actors first, as the targets would): every batch sent is stored once.
for i in 0 1 2 3; do kill -TERM "${pid_of[$i]}"; done
for i in 0 1 2 3; do wait "${pid_of[$i]}" || fail "actor $i exited with $?"; done
kill -TERM "${pid_of[learner]}"; wait "${pid_of[learner]}" || fail "the learner exited with $?"
kill -TERM "${pid_of[replay]}"; wait "${pid_of[replay]}" || fail "the replay server exited with $?"
pids=()
sent=0
for i in 0 1 2 3; do
  log="$scratch/ddpgfd-actor@$i.service.log"
  b=$(sed -n 's/.*stopped after [0-9]* env steps, .*, \([0-9]*\) batches, weights.*/\1/p' "$log")
  [[ -n "$b" ]] || fail "actor $i: no final line"
  ! grep -q "stopping with [0-9]* unacknowledged" "$log" || fail "actor $i: $(grep "stopping with" "$log" | tail -1)"
  sent=$((sent + b))
done
stored=$(sed -n 's/.*stopping: stored \([0-9]*\) batches.*/\1/p' "$scratch/ddpgfd-replay.service.log")
duplicates=$(sed -n 's/.*stopping: stored [0-9]* batches ([0-9]* transitions), \([0-9]*\) duplicates.*/\1/p' "$scratch/ddpgfd-replay.service.log")
updates=$(sed -n 's/.*stopped at update \([0-9]*\),.*/\1/p' "$scratch/ddpgfd-learner.service.log")
echo "three hosts: the actors sent $sent batches, the replay server stored ${stored:-0} (${duplicates:-?} resent copies dropped), the learner made ${updates:-0} updates"
[[ "${stored:-0}" -eq "$sent" ]] || fail "stored ${stored:-0} of $sent batches: not exactly once"
[[ "${updates:-0}" -gt 1000 ]] || fail "the learner made only ${updates:-0} updates"
echo "three_host_test: OK"
