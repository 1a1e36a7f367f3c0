/* The plant's node for a real arm's cycle, with a flat C interface a foreign caller (varimp-franka, Python
 * ctypes) can use without the node's headers: the same plant node and plant guard varimp_plant runs (lock-step
 * handshake: the command must answer the state of this cycle; a late one is stale and ignored; the torque and
 * rate limits; the watchdog; EmergencyStop and its release), plus the frames the arm's side sends (JointState,
 * PlantStatus, FtWrench). The robot's cycle is the node's step: step k's state goes out, the link waits at most
 * the cycle's budget for the command that answers k, and the watchdog counts the steps without one.
 *
 * A missed answer: the applied torque ramps from the last accepted command toward zero at the arm's torque-rate
 * limit (vi_robot_link_torque), so a missed cycle never makes the torque jump; after the watchdog the node
 * brakes and the caller stops the motion. All arrays are the arm's 7 joints, SI units. */
#ifndef VI_ROBOT_LINK_H
#define VI_ROBOT_LINK_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

enum { VI_ROBOT_LINK_DOF = 7 };

/* PlantStatus.Faults bit the caller adds when the robot itself reported an error (a reflex, a communication
 * violation): the DBC's ROBOT_ERROR */
unsigned vi_robot_link_robot_error_bit(void);

/* Bytes of the link's state, for a caller that allocates it (aligned to 16). */
size_t vi_robot_link_size(void);

/* tau_max_Nm: the arm's torque limits, rate_max_Nm_s its torque-rate limit, dt_s its cycle, watchdog_s the
 * time without an accepted command that brakes, budget_s how long a cycle waits for its command, startup_s how
 * long the first state waits for a controller, repeat_s how often it is sent again meanwhile. 0, or 1 if a
 * parameter is out of range. */
int vi_robot_link_init(void *link, const double tau_max_Nm[VI_ROBOT_LINK_DOF], double rate_max_Nm_s, double dt_s,
                       double watchdog_s, double budget_s, double startup_s, double repeat_s);

/* Step k's wait begins (now_s: the caller's clock; read only before the first command). The wait kind:
 * 1 command (running), 2 start (no controller yet), 3 braked. */
int vi_robot_link_begin(void *link, long k, double now_s);
/* How long the wait may go on without a frame [us]. */
long long vi_robot_link_slice_us(const void *link, double now_s);
/* A received frame (fd: a CAN FD frame, as the DBC wants each message). Returns 1 command, 2 EmergencyStop,
 * 3 FtWrench, 0 other or refused; *over is set to 1 when step k's wait is over (its command came, accepted or
 * refused). */
int vi_robot_link_on_frame(void *link, uint32_t id, int fd, const uint8_t *data, unsigned len, int *over);
/* The wait went silent for its slice: bit 1 send the first state again, bit 2 the wait is over. */
int vi_robot_link_on_silence(void *link, double now_s);
/* The wait is over: the watchdog's tick. 0 when the start found no controller. */
int vi_robot_link_end(void *link, double now_s);
/* 1 if step k's command was accepted during its wait. */
int vi_robot_link_answered(const void *link, long k);
/* The torque to apply this step [Nm]: the accepted command; after a missed answer the previous applied torque
 * moved toward zero by at most rate_max_Nm_s dt_s; zero while braked or before the first command. Returns 1 when
 * the arm is braked (the caller stops the motion), else 0. */
int vi_robot_link_torque(void *link, double tau_Nm[VI_ROBOT_LINK_DOF]);
/* The link's latched PlantStatus fault bits (with robot_faults added by vi_robot_link_status_frame). */
unsigned vi_robot_link_faults(const void *link);

/* The frames of step k: JointState (q, dq, tau_J measured; the arm compensates its own gravity), PlantStatus
 * (with robot_faults ORed in, latched) and FtWrench (the robot's estimate of the external wrench at the TCP, O
 * frame, source 3). Each writes id, data (64 bytes room) and len; 0 on success, else the codec's error. */
int vi_robot_link_state_frame(void *link, long k, const double q_rad[VI_ROBOT_LINK_DOF],
                              const double dq_rad_s[VI_ROBOT_LINK_DOF], const double tau_J_Nm[VI_ROBOT_LINK_DOF],
                              uint32_t *id, uint8_t *data, unsigned *len);
int vi_robot_link_status_frame(void *link, long k, unsigned robot_faults, uint32_t *id, uint8_t *data, unsigned *len);
int vi_robot_link_wrench_frame(void *link, const double O_F_ext_N_Nm[6], uint32_t *id, uint8_t *data, unsigned *len);

/* Authenticated frames (--auth-key, protocol/frame_auth.h), after init: the arm's side draws the session, as
 * varimp_plant does, and takes a frame only by its tag. 0, or 1 with why[size] naming the key file and its fault. */
int vi_robot_link_auth(void *link, const char *key_path, char *why, size_t size);
/* With authentication: the AuthTag that goes out right after the frame (id, data, len) just made, written like a
 * frame; 0, or the codec's error (VI_E_ARG without authentication). */
int vi_robot_link_tag_frame(void *link, uint32_t id, const uint8_t *data, unsigned len, uint32_t *tag_id, uint8_t *tag,
                            unsigned *tag_len);
/* With authentication: counts[0] frames refused by their tags, counts[1] stops that acted without one. */
void vi_robot_link_auth_counts(const void *link, uint64_t counts[2]);

#ifdef __cplusplus
}
#endif
#endif
