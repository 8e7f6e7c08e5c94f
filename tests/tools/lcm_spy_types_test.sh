#!/usr/bin/env bash
# Every channel of the channel table is readable in lcm-spy. channel_message_bytes
# lists the table (bus::ChannelTable::Default(): channel, type, bus) and writes
# one LCM-encoded message per channel with hand-chosen values (a DDS channel's
# message is the same bytes: the mirror republishes the envelope's LCM payload
# unchanged onto the training URL). DecodeChannelMessages finds each message's
# class by its fingerprint exactly as lcm-spy does — lcm-spy's own
# lcm.spy.LCMTypeDatabase over the class path tools/lcm-spy gives it (lcm.jar,
# jchart2d.jar, the project's types jar) — decodes it and prints a few fields, which must be
# the values written below by hand. A channel added to the table without a type
# in the jar, a stale jar (another fingerprint) or a wrong field fails here.
#   tests/tools/lcm_spy_types_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build="$1"; src="$2"
jar="$build/ddpgfd_lcmtypes.jar"
lcm_jar=/usr/share/java/lcm.jar
chart_jar=/usr/share/java/jchart2d.jar  # lcm-spy's plots; its type scan reports lcm.jar's chart classes without it
[[ -f "$jar" ]] || { echo "FAIL: no $jar"; exit 1; }
[[ -f "$lcm_jar" ]] || { echo "FAIL: no $lcm_jar (scripts/setup installs liblcm-java)"; exit 1; }
[[ -f "$chart_jar" ]] || { echo "FAIL: no $chart_jar (scripts/setup installs libjchart2d-java)"; exit 1; }
work="$(mktemp -d)"; trap 'rm -rf "$work"' EXIT
mkdir "$work/bytes" "$work/classes"
"$build/tests/channel_message_bytes" "$work/bytes" > "$work/manifest"
cat "$work/manifest"
javac -nowarn -cp "$lcm_jar:$jar" -d "$work/classes" "$src/tests/tools/DecodeChannelMessages.java"

# The class path tools/lcm-spy gives lcm-spy (lcm.jar, jchart2d.jar, the types jar), and this decoder.
spy_cp="$lcm_jar:$chart_jar:$jar"
status=0
out="$(java -cp "$spy_cp:$work/classes" DecodeChannelMessages "$work/manifest")" || status=$?
echo "$out"
expected="TRANSITIONS ddpgfd_msgs.transition_batch_t utime=1765000000000101 seq=17 actor_id=2 stream_id=9001 num_transitions=2 transitions[1].episode_step=17 transitions[1].a[1]=-0.75 transitions[1].r=10.0 transitions[1].done=true
TRANSITION_ACK ddpgfd_msgs.transition_ack_t utime=1765000000000102 seq=4 actor_id=2 stream_id=9001 acked_seq=16 server_id=77
SAMPLE_REQUEST ddpgfd_msgs.sample_request_t utime=1765000000000103 request_id=300 batch_size=256 num_batches=4 beta=1.0 demos_only=true
SAMPLE_RESPONSE ddpgfd_msgs.sample_response_t utime=1765000000000104 request_id=300 status=0 replay_size=12000 num_items=1 items[0].key.slot=4711 items[0].probability=0.015625 items[0].is_weight=0.75 items[0].transition.is_demo=true items[0].transition.s[2]=1.0
PRIORITY_UPDATE ddpgfd_msgs.priority_update_t utime=1765000000000105 learner_step=4000 request_id=300 num_items=2 keys[1].slot=4712 keys[1].generation=5 priorities[1]=0.25
POLICY_WEIGHTS ddpgfd_msgs.policy_weights_t utime=1765000000000106 version=12 obs_dim=3 act_dim=2 obs_inv_std[2]=4.0 num_layers=1 layer_activation[0]=2 num_values=8 values[7]=-0.125
EPISODE_REPORT ddpgfd_msgs.episode_report_t utime=1765000000000107 actor_id=1 episode_id=33 task=slot reward=sparse steps=17 sparse_return=10.0 success=true
LEARNER_STATS ddpgfd_msgs.learner_stats_t utime=1765000000000108 learner_step=4000 pretraining=false policy_version=12 updates_per_s=812.5 critic_loss=0.375
REPLAY_STATS ddpgfd_msgs.replay_stats_t utime=1765000000000109 size=12000 num_demos=2000 capacity=100000 replay_ratio=40.0 inserts_blocked=true
ACTOR_STATS ddpgfd_msgs.actor_stats_t utime=1765000000000110 actor_id=1 env_steps_total=5000 policy_version=12 steps_per_s=5.5 waiting=true
ROBOT_STATE ddpgfd_msgs.robot_state_t utime=1765000000123456 seq=42 mode=2 q[6]=3.3161 f_ext[2]=-40.5
ROBOT_COMMAND ddpgfd_msgs.robot_command_t utime=1765000000000007 state_seq=41 mode=1 qd[1]=-0.25
AGENT_COMMAND ddpgfd_msgs.agent_command_t utime=1765000000000008 source_id=3 policy_version=77 qd[6]=0.125
SAFETY_STATUS ddpgfd_msgs.safety_status_t utime=1765000000654321 state=3 fault_code=2 ticks=123456 wakeup_p99_us=226.5 velocity_limited[3]=true
SAFETY_CONTROL ddpgfd_msgs.safety_control_t utime=1765000000000111 seq=2 source_id=9 gate_session_id=1765000000654321 command=1
SCENE_STATE ddpgfd_msgs.scene_state_t utime=1765000000000009 source=2 reset_id=5 socket_pos[0]=0.675 socket_quat[0]=1.0
SCENE_RESET ddpgfd_msgs.scene_reset_t utime=1765000000000010 reset_id=6 seed=123
BENCH_LCM ddpgfd_msgs.bench_payload_t utime=1765000000000112 seq=1 num_bytes=4 data[3]=127
BENCH_DDS ddpgfd_msgs.bench_payload_t utime=1765000000000112 seq=2 num_bytes=4 data[3]=-128"
if ((status != 0)) || [[ "$out" != "$expected" ]]; then
  echo "FAIL (decoder exit $status): expected"; echo "$expected"
  diff <(echo "$expected") <(echo "$out") || true
  exit 1
fi

# The decoder's failure paths are live: a message whose fingerprint no class on
# the class path has is reported by channel and fails, both for one corrupted
# message and for every channel when the types jar is missing from the class path.
awk '$1 == "POLICY_WEIGHTS" { $4 = $4 ".bad" } { print }' "$work/manifest" > "$work/manifest.bad"
bad="$work/bytes/POLICY_WEIGHTS.bin.bad"
cp "$work/bytes/POLICY_WEIGHTS.bin" "$bad"
printf '\xff' | dd of="$bad" bs=1 count=1 conv=notrunc status=none
if out="$(java -cp "$spy_cp:$work/classes" DecodeChannelMessages "$work/manifest.bad")"; then
  echo "FAIL: a message with an unknown fingerprint decoded"; exit 1
fi
grep -q '^POLICY_WEIGHTS NOT FOUND' <<< "$out" || { echo "FAIL: unknown fingerprint not reported: $out"; exit 1; }
[[ "$(grep -c 'NOT FOUND' <<< "$out")" == 1 ]] || { echo "FAIL: $out"; exit 1; }
if out="$(java -cp "$lcm_jar:$chart_jar:$work/classes" DecodeChannelMessages "$work/manifest")"; then
  echo "FAIL: decoded without the types jar on the class path"; exit 1
fi
[[ "$(grep -c ' NOT FOUND' <<< "$out")" == "$(wc -l < "$work/manifest")" ]] ||
  { echo "FAIL: without the types jar every channel must be NOT FOUND: $out"; exit 1; }

# And the wrapper puts that jar on lcm-spy's class path.
grep -q 'ddpgfd_lcmtypes.jar' "$src/tools/lcm-spy"
echo "OK: lcm-spy finds and decodes the type of all $(wc -l < "$work/manifest") channels of the channel table"
