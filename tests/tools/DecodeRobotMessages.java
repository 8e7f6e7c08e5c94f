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
  }
}
