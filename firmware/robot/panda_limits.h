/* The Panda's joint position and velocity limits (Franka Emika's FCI documentation, robot and interface
 * specifications) and the plausibility check of a received joint state: a CRC-valid state the arm cannot be
 * in is a corrupted sensor or plant (the controller's supervisor latches STATE_IMPLAUSIBLE at once). The
 * CAN encoding cannot carry NaN or Inf; a plant clips a value beyond a signal's range to the range's end,
 * and a non-finite one to its lower end (+-8.39 rad, +-83.9 rad/s), which lie outside these limits, so the
 * check catches those too. Pure function, no allocation. */
#ifndef VI_PANDA_LIMITS_H
#define VI_PANDA_LIMITS_H

#include "robot/panda_kinematics.h"

#ifdef __cplusplus
extern "C" {
#endif

extern const double VI_PANDA_Q_MIN_RAD[VI_PANDA_DOF];
extern const double VI_PANDA_Q_MAX_RAD[VI_PANDA_DOF];
extern const double VI_PANDA_DQ_MAX_RAD_S[VI_PANDA_DOF];

/* Margins of the check beyond the limits: a simulated arm (no mechanical stop) or a braking one may
 * overshoot a little; a real one cannot pass its stops or run at twice its rated speed. */
enum { VI_PANDA_DQ_MARGIN_FACTOR = 2 };
#define VI_PANDA_Q_MARGIN_RAD 0.2

/* Which check a joint state failed (CtrlStatus.BadLimit in the DBC). */
typedef enum {
    VI_LIMIT_NONE = 0,
    VI_LIMIT_POSITION_LOW = 1,
    VI_LIMIT_POSITION_HIGH = 2,
    VI_LIMIT_SPEED = 3,
    VI_LIMIT_NONFINITE = 4
} vi_limit;

/* VI_OK when every q is finite and within [q_min - margin, q_max + margin] and every |dq| finite and at most
 * VI_PANDA_DQ_MARGIN_FACTOR * dq_max; otherwise VI_E_NONFINITE or VI_E_RANGE with *joint_out (may be NULL) the
 * first offending joint, 0-based, and *limit_out (may be NULL) the check it failed (a vi_limit). Both are left
 * as they were when the state passes. */
int vi_panda_state_check(const double q_rad[VI_PANDA_DOF], const double dq_rad_s[VI_PANDA_DOF], int *joint_out,
                         int *limit_out);

#ifdef __cplusplus
}
#endif
#endif
