#!/usr/bin/env bash
# Two hosts on one machine: network namespaces joined by a veth pair; two sim
# actors in one, the replay server and the learner in the other. Training must
# proceed across the link: every actor step stored, the learner updating on
# them. LCM runs with ttl=1 and Cyclone DDS on the veth interfaces with unicast
# peers, so nothing leaves the two namespaces (there is no route out of them).
#   tests/integration/two_host_test.sh BUILD_DIR
set -euo pipefail
build="$1"
id=$$
ns_a="ddpgfd-a-$id" ns_b="ddpgfd-b-$id" va="va$id" vb="vb$id"
dir="$(mktemp -d)"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done
  ip netns del "$ns_a" 2>/dev/null || true
  ip netns del "$ns_b" 2>/dev/null || true
  [[ "${keep:-0}" == 1 ]] || rm -rf "$dir"
}
trap cleanup EXIT
fail() { echo "two_host_test: $*" >&2; keep=1; echo "logs kept in $dir" >&2; exit 1; }

if ! ip netns add "$ns_a" 2>/dev/null; then
  echo "two_host_test: cannot create network namespaces (needs root)" >&2
  exit 77
fi
ip netns add "$ns_b"
ip link add "$va" type veth peer name "$vb"
ip link set "$va" netns "$ns_a"
ip link set "$vb" netns "$ns_b"
for side in "a 10.77.0.1 $va" "b 10.77.0.2 $vb"; do
  read -r name addr dev <<< "$side"
  ns="ddpgfd-$name-$id"
  ip -n "$ns" link set lo up
  ip -n "$ns" addr add "$addr/24" dev "$dev"
  ip -n "$ns" link set "$dev" up multicast on
  ip -n "$ns" route add 224.0.0.0/4 dev "$dev"
  cat > "$dir/$name.xml" <<XML
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface name="$dev"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>50</MaxAutoParticipantIndex>
      <Peers><Peer address="10.77.0.1"/><Peer address="10.77.0.2"/></Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
XML
done
# Across hosts DDS Security is required: one set of credentials, each process its own role.
"$build/tools/ddpgfd" security init "$dir/credentials" > /dev/null
bus=(--bus.lcm_training_url "udpm://239.255.76.68:7668?ttl=1" --bus.lcm_robot_url "udpm://239.255.76.67:7667?ttl=1"
     --bus.dds_security "$dir/credentials")
"$build/tools/ddpgfd" demos --task slot --count 10 --seed 1 --out "$dir/demos.lcmlog" > /dev/null
"$build/tools/ddpgfd" normalizer --task slot --out "$dir/normalizer.nn" > /dev/null
in_b() { exec ip netns exec "$ns_b" env CYCLONEDDS_URI="file://$dir/b.xml" "$@"; }
in_a() { exec ip netns exec "$ns_a" env CYCLONEDDS_URI="file://$dir/a.xml" "$@"; }
in_b "$build/replay_server/ddpgfd-replay" --demos "$dir/demos.lcmlog" --n_step 10 --gamma 0.97 \
  --rate_limiter.replay_ratio 10 --rate_limiter.min_size 64 --data_dir "$dir/replay" "${bus[@]}" > "$dir/replay.log" 2>&1 &
pids+=($!); replay=$!
in_b "$build/learner/ddpgfd-learner" --normalizer "$dir/normalizer.nn" "${bus[@]}" > "$dir/learner.log" 2>&1 &
pids+=($!); learner=$!
actors=()
for i in 0 1; do
  in_a timeout 180 "$build/actor/ddpgfd-actor" --task slot --actor_id "$i" --seed "$((i + 1))" --max_env_steps 1500 \
    "${bus[@]}" > "$dir/actor-$i.log" 2>&1 &
  pids+=($!); actors+=($!)
done
for a in "${actors[@]}"; do wait "$a" || fail "an actor failed (status $?): $(tail -3 "$dir"/actor-*.log)"; done
kill -TERM "$learner"; wait "$learner" || fail "learner exited with $?"
kill -TERM "$replay"; wait "$replay" || fail "replay exited with $?"

stored=$(sed -n 's/.*stopping: stored [0-9]* batches (\([0-9]*\) transitions).*/\1/p' "$dir/replay.log")
updates=$(sed -n 's/.*stopped at update \([0-9]*\),.*/\1/p' "$dir/learner.log")
steps=0
for i in 0 1; do
  s=$(sed -n 's/.*stopped after \([0-9]*\) env steps.*/\1/p' "$dir/actor-$i.log")
  grep -q "acting with weights version" "$dir/actor-$i.log" || fail "actor $i never got weights across the link"
  steps=$((steps + s))
done
echo "two hosts: actors took $steps steps, the replay server stored ${stored:-0}, the learner made ${updates:-0} updates"
[[ "${stored:-0}" -eq "$steps" ]] || fail "stored ${stored:-0} of $steps transitions"
[[ "${updates:-0}" -gt 10000 ]] || fail "the learner made only ${updates:-0} updates"
