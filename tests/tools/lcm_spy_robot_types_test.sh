#!/usr/bin/env bash
# The robot bus's channels (ROBOT_STATE, ROBOT_COMMAND, AGENT_COMMAND,
# SAFETY_STATUS, SCENE_STATE, SCENE_RESET) are readable in lcm-spy: the project's types
# jar (what tools/lcm-spy puts on lcm-spy's class path) decodes, in Java,
# messages the C++ side encoded, field for field. A stale jar (another
# fingerprint) or a missing class fails here.
#   tests/tools/lcm_spy_robot_types_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build="$1"; src="$2"
jar="$build/ddpgfd_lcmtypes.jar"
[[ -f "$jar" ]] || { echo "no $jar"; exit 1; }
work="$(mktemp -d)"; trap 'rm -rf "$work"' EXIT
"$build/tests/robot_message_bytes" "$work"
cp "$src/tests/tools/DecodeRobotMessages.java" "$work/"
javac -nowarn -cp "/usr/share/java/lcm.jar:$jar" -d "$work" "$work/DecodeRobotMessages.java"
out="$(java -cp "/usr/share/java/lcm.jar:$jar:$work" DecodeRobotMessages "$work")"
echo "$out"
expected="robot_state 1765000000123456 42 2 3.3161 -40.5
safety_status 1765000000654321 3 2 123456 226.5 true
robot_command 1765000000000007 41 1 -0.25
agent_command 1765000000000008 3 77 0.125
scene_state 1765000000000009 2 5 0.675 1.0
scene_reset 1765000000000010 6 123"
if [[ "$out" != "$expected" ]]; then
  echo "FAIL: expected"; echo "$expected"; exit 1
fi
# And the wrapper finds that jar.
grep -q 'ddpgfd_lcmtypes.jar' "$src/tools/lcm-spy"
echo "OK: lcm-spy's types decode every robot-bus type"
