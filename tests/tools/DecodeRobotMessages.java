// Decodes what robot_message_bytes wrote with the project's lcm-spy types
// jar (lcm-gen's Java classes, checked against their fingerprints as
// lcm-spy does) and prints the fields the test compares.
import java.nio.file.Files;
import java.nio.file.Path;

public class DecodeRobotMessages {
  public static void main(String[] args) throws Exception {
    ddpgfd_msgs.robot_state_t s = new ddpgfd_msgs.robot_state_t(Files.readAllBytes(Path.of(args[0], "robot_state.bin")));
    System.out.println("robot_state " + s.utime + " " + s.seq + " " + s.mode + " " + s.q[6] + " " + s.f_ext[2]);
    ddpgfd_msgs.safety_status_t t = new ddpgfd_msgs.safety_status_t(Files.readAllBytes(Path.of(args[0], "safety_status.bin")));
    System.out.println("safety_status " + t.utime + " " + t.state + " " + t.fault_code + " " + t.ticks + " " + t.wakeup_p99_us + " " + t.velocity_limited[3]);
    ddpgfd_msgs.robot_command_t c = new ddpgfd_msgs.robot_command_t(Files.readAllBytes(Path.of(args[0], "robot_command.bin")));
    System.out.println("robot_command " + c.utime + " " + c.state_seq + " " + c.mode + " " + c.qd[1]);
    ddpgfd_msgs.agent_command_t a = new ddpgfd_msgs.agent_command_t(Files.readAllBytes(Path.of(args[0], "agent_command.bin")));
    System.out.println("agent_command " + a.utime + " " + a.source_id + " " + a.policy_version + " " + a.qd[6]);
    ddpgfd_msgs.scene_state_t e = new ddpgfd_msgs.scene_state_t(Files.readAllBytes(Path.of(args[0], "scene_state.bin")));
    System.out.println("scene_state " + e.utime + " " + e.source + " " + e.reset_id + " " + e.socket_pos[0] + " " + e.socket_quat[0]);
    ddpgfd_msgs.scene_reset_t r = new ddpgfd_msgs.scene_reset_t(Files.readAllBytes(Path.of(args[0], "scene_reset.bin")));
    System.out.println("scene_reset " + r.utime + " " + r.reset_id + " " + r.seed);
  }
}
