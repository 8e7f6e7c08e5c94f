// Decodes what channel_message_bytes wrote, one message per channel of the
// channel table, the way lcm-spy does (lcm.spy.Spy's subscriber): the first 8
// bytes are the fingerprint, lcm-spy's own type database (lcm.spy.LCMTypeDatabase:
// every class on the class path with a static LCM_FINGERPRINT) gives the class,
// and its DataInput constructor decodes the message. Prints per channel the
// class found and a few fields; a channel whose fingerprint no class on the
// class path has, a class other than the channel table's type, or bytes left
// over fail (exit 1) with a line naming the channel.
//   java -cp lcm.jar:TYPES_JAR:. DecodeChannelMessages MANIFEST
// MANIFEST: lines "CHANNEL TYPE BUS FILE" (channel_message_bytes' output).
import java.io.DataInput;
import java.io.PrintStream;
import java.nio.file.Files;
import java.nio.file.Path;
import java.util.List;

import ddpgfd_msgs.*;
import lcm.lcm.LCMDataInputStream;
import lcm.spy.LCMTypeDatabase;

public class DecodeChannelMessages {
  public static void main(String[] args) throws Exception {
    // The database prints "Found N LCM types" on stdout; keep stdout for the fields.
    PrintStream out = System.out;
    System.setOut(System.err);
    LCMTypeDatabase types = new LCMTypeDatabase();
    System.setOut(out);

    List<String> lines = Files.readAllLines(Path.of(args[0]));
    int failures = 0;
    if (lines.isEmpty()) {
      System.err.println("no channels in " + args[0]);
      failures++;
    }
    for (String line : lines) {
      String[] f = line.trim().split("\\s+");
      if (f.length != 4) {
        System.err.println("bad manifest line: " + line);
        failures++;
        continue;
      }
      String channel = f[0], type = f[1], bus = f[2];
      byte[] data = Files.readAllBytes(Path.of(f[3]));
      // As lcm.spy.Spy: the fingerprint, then back to the start and decode from there.
      LCMDataInputStream ins = new LCMDataInputStream(data, 0, data.length);
      long fingerprint = ins.readLong();
      ins.reset();
      Class<?> cls = types.getClassByFingerprint(fingerprint);
      if (cls == null) {
        System.out.printf("%s NOT FOUND: no class on the class path has fingerprint %016x (%s, %s)%n",
                          channel, fingerprint, type, bus);
        failures++;
        continue;
      }
      if (!cls.getName().equals(type)) {
        System.out.printf("%s WRONG CLASS: fingerprint %016x is %s, the channel table says %s%n",
                          channel, fingerprint, cls.getName(), type);
        failures++;
        continue;
      }
      Object msg = cls.getConstructor(DataInput.class).newInstance(ins);
      if (ins.available() != 0) {
        System.out.printf("%s %s: %d of %d bytes left after decoding%n", channel, type, ins.available(), data.length);
        failures++;
        continue;
      }
      String fields = Fields(msg);
      if (fields == null) {
        System.out.printf("%s %s: no fields chosen for this type in DecodeChannelMessages.java%n", channel, type);
        failures++;
        continue;
      }
      System.out.println(channel + " " + cls.getName() + " " + fields);
    }
    System.exit(failures == 0 ? 0 : 1);
  }

  // A few fields of each type, scalars and array elements, nested ones included.
  // By class name, so that only the class found is loaded (a type missing from
  // the jar is reported above, not thrown here).
  static String Fields(Object o) {
    return switch (o.getClass().getName()) {
      case "ddpgfd_msgs.transition_batch_t" -> {
        transition_batch_t m = (transition_batch_t) o;
        yield "utime=" + m.utime + " seq=" + m.seq + " actor_id=" + m.actor_id + " stream_id=" + m.stream_id +
               " num_transitions=" + m.num_transitions + " transitions[1].episode_step=" + m.transitions[1].episode_step +
               " transitions[1].a[1]=" + m.transitions[1].a[1] + " transitions[1].r=" + m.transitions[1].r +
               " transitions[1].done=" + m.transitions[1].done;
      }
      case "ddpgfd_msgs.transition_ack_t" -> {
        transition_ack_t m = (transition_ack_t) o;
        yield "utime=" + m.utime + " seq=" + m.seq + " actor_id=" + m.actor_id + " stream_id=" + m.stream_id +
               " acked_seq=" + m.acked_seq + " server_id=" + m.server_id;
      }
      case "ddpgfd_msgs.sample_request_t" -> {
        sample_request_t m = (sample_request_t) o;
        yield "utime=" + m.utime + " request_id=" + m.request_id + " batch_size=" + m.batch_size +
               " num_batches=" + m.num_batches + " beta=" + m.beta + " demos_only=" + m.demos_only;
      }
      case "ddpgfd_msgs.sample_response_t" -> {
        sample_response_t m = (sample_response_t) o;
        yield "utime=" + m.utime + " request_id=" + m.request_id + " status=" + m.status + " replay_size=" + m.replay_size +
               " num_items=" + m.num_items + " items[0].key.slot=" + m.items[0].key.slot +
               " items[0].probability=" + m.items[0].probability + " items[0].is_weight=" + m.items[0].is_weight +
               " items[0].transition.is_demo=" + m.items[0].transition.is_demo +
               " items[0].transition.s[2]=" + m.items[0].transition.s[2];
      }
      case "ddpgfd_msgs.priority_update_t" -> {
        priority_update_t m = (priority_update_t) o;
        yield "utime=" + m.utime + " learner_step=" + m.learner_step + " request_id=" + m.request_id +
               " num_items=" + m.num_items + " keys[1].slot=" + m.keys[1].slot + " keys[1].generation=" +
               m.keys[1].generation + " priorities[1]=" + m.priorities[1];
      }
      case "ddpgfd_msgs.policy_weights_t" -> {
        policy_weights_t m = (policy_weights_t) o;
        yield "utime=" + m.utime + " version=" + m.version + " obs_dim=" + m.obs_dim + " act_dim=" + m.act_dim +
               " obs_inv_std[2]=" + m.obs_inv_std[2] + " num_layers=" + m.num_layers +
               " layer_activation[0]=" + m.layer_activation[0] + " num_values=" + m.num_values + " values[7]=" + m.values[7];
      }
      case "ddpgfd_msgs.episode_report_t" -> {
        episode_report_t m = (episode_report_t) o;
        yield "utime=" + m.utime + " actor_id=" + m.actor_id + " episode_id=" + m.episode_id + " task=" + m.task +
               " reward=" + m.reward + " steps=" + m.steps + " sparse_return=" + m.sparse_return + " success=" + m.success;
      }
      case "ddpgfd_msgs.learner_stats_t" -> {
        learner_stats_t m = (learner_stats_t) o;
        yield "utime=" + m.utime + " learner_step=" + m.learner_step + " pretraining=" + m.pretraining +
               " policy_version=" + m.policy_version + " updates_per_s=" + m.updates_per_s + " critic_loss=" + m.critic_loss;
      }
      case "ddpgfd_msgs.replay_stats_t" -> {
        replay_stats_t m = (replay_stats_t) o;
        yield "utime=" + m.utime + " size=" + m.size + " num_demos=" + m.num_demos + " capacity=" + m.capacity +
               " replay_ratio=" + m.replay_ratio + " inserts_blocked=" + m.inserts_blocked;
      }
      case "ddpgfd_msgs.actor_stats_t" -> {
        actor_stats_t m = (actor_stats_t) o;
        yield "utime=" + m.utime + " actor_id=" + m.actor_id + " env_steps_total=" + m.env_steps_total +
               " policy_version=" + m.policy_version + " steps_per_s=" + m.steps_per_s + " waiting=" + m.waiting;
      }
      case "ddpgfd_msgs.robot_state_t" -> {
        robot_state_t m = (robot_state_t) o;
        yield "utime=" + m.utime + " seq=" + m.seq + " mode=" + m.mode + " q[6]=" + m.q[6] + " f_ext[2]=" + m.f_ext[2];
      }
      case "ddpgfd_msgs.robot_command_t" -> {
        robot_command_t m = (robot_command_t) o;
        yield "utime=" + m.utime + " state_seq=" + m.state_seq + " mode=" + m.mode + " qd[1]=" + m.qd[1];
      }
      case "ddpgfd_msgs.agent_command_t" -> {
        agent_command_t m = (agent_command_t) o;
        yield "utime=" + m.utime + " source_id=" + m.source_id + " policy_version=" + m.policy_version +
               " qd[6]=" + m.qd[6];
      }
      case "ddpgfd_msgs.safety_status_t" -> {
        safety_status_t m = (safety_status_t) o;
        yield "utime=" + m.utime + " state=" + m.state + " fault_code=" + m.fault_code + " ticks=" + m.ticks +
               " wakeup_p99_us=" + m.wakeup_p99_us + " velocity_limited[3]=" + m.velocity_limited[3];
      }
      case "ddpgfd_msgs.safety_control_t" -> {
        safety_control_t m = (safety_control_t) o;
        yield "utime=" + m.utime + " seq=" + m.seq + " source_id=" + m.source_id + " gate_session_id=" +
               m.gate_session_id + " command=" + m.command;
      }
      case "ddpgfd_msgs.scene_state_t" -> {
        scene_state_t m = (scene_state_t) o;
        yield "utime=" + m.utime + " source=" + m.source + " reset_id=" + m.reset_id +
               " socket_pos[0]=" + m.socket_pos[0] + " socket_quat[0]=" + m.socket_quat[0];
      }
      case "ddpgfd_msgs.scene_reset_t" -> {
        scene_reset_t m = (scene_reset_t) o;
        yield "utime=" + m.utime + " reset_id=" + m.reset_id + " seed=" + m.seed;
      }
      case "ddpgfd_msgs.bench_payload_t" -> {
        bench_payload_t m = (bench_payload_t) o;
        yield "utime=" + m.utime + " seq=" + m.seq + " num_bytes=" + m.num_bytes + " data[3]=" + m.data[3];
      }
      default -> null;
    };
  }
}
