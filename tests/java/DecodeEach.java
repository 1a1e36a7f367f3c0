// Decodes one message of each varimp LCM type with the Java classes the build puts in varimp_lcm.jar, as
// lcm-spy does: its type database (lcm.spy.LCMTypeDatabase) scans the class path and finds each message's
// class by the fingerprint in its first 8 bytes; the class's constructor decodes it (checking the fingerprint).
// Prints the classes found and a few fields as key=value lines.
import java.nio.ByteBuffer;
import java.nio.file.Files;
import java.nio.file.Paths;

public class DecodeEach {
    public static void main(String[] args) throws Exception {
        lcm.spy.LCMTypeDatabase db = new lcm.spy.LCMTypeDatabase();
        for (int i = 0; i < args.length; ++i) {
            long fingerprint = ByteBuffer.wrap(Files.readAllBytes(Paths.get(args[i]))).getLong();
            Class<?> c = db.getClassByFingerprint(fingerprint);
            System.out.println("spy[" + i + "]=" + (c == null ? "unknown" : c.getName()));
        }
        varimp.telemetry_t tm = new varimp.telemetry_t(Files.readAllBytes(Paths.get(args[0])));
        System.out.println("telemetry_t.seq=" + tm.seq);
        System.out.println("telemetry_t.q_rad[3]=" + tm.q_rad[3]);
        System.out.println("telemetry_t.fault_bits=" + tm.fault_bits);
        varimp.ground_truth_t gt = new varimp.ground_truth_t(Files.readAllBytes(Paths.get(args[1])));
        System.out.println("ground_truth_t.step=" + gt.step);
        System.out.println("ground_truth_t.door_angle_rad=" + gt.door_angle_rad);
        varimp.human_force_t hf = new varimp.human_force_t(Files.readAllBytes(Paths.get(args[2])));
        System.out.println("human_force_t.O_F_N[0]=" + hf.O_F_N[0]);
        System.out.println("human_force_t.valid_for_ms=" + hf.valid_for_ms);
    }
}
