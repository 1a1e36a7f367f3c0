/* The Panda's joint position and velocity limits (Franka Emika's FCI documentation, robot and interface
 * specifications) and the plausibility check of a received joint state: a CRC-valid state the arm cannot be
 * in is a corrupted sensor or plant (the controller's supervisor latches STATE_IMPLAUSIBLE at once). The
 * CAN encoding cannot carry NaN or Inf; a plant clips a value beyond a signal's range to the range's end,
 * and a non-finite one to its lower end (+-8.39 rad, +-83.9 rad/s), which lie outside these limits, so the
 * check catches those too. Pure function, no allocation. */
#ifndef VI_PANDA_LIMITS_H
#define VI_PANDA_LIMITS_H

#include "protocol/varimp_codes.h"
#include "robot/panda_declared.h"

#ifdef __cplusplus
extern "C" {
#endif

/* An arm's limits (VI_ARM_LIMITS[VI_ARM_PANDA], VI_ARM_LIMITS[VI_ARM_FR3]: declared/panda.toml, fr3.toml). */
typedef struct vi_arm_limits {
    double q_min_rad[VI_PANDA_DOF], q_max_rad[VI_PANDA_DOF]; /* joint ranges [rad] */
    double dq_max_rad_s[VI_PANDA_DOF];                       /* rated joint speeds [rad/s] */
    double tau_max_Nm[VI_PANDA_DOF];                         /* joint torques [Nm] */
    double tau_rate_max_Nm_s;                                /* |d tau / dt| [Nm/s] */
    double q_margin_rad, dq_margin_factor;                   /* the plausibility check's margins */
} vi_arm_limits;
extern const vi_arm_limits VI_ARM_LIMITS[VI_ARM_COUNT];

extern const double VI_PANDA_Q_MIN_RAD[VI_PANDA_DOF];
extern const double VI_PANDA_Q_MAX_RAD[VI_PANDA_DOF];
extern const double VI_PANDA_DQ_MAX_RAD_S[VI_PANDA_DOF];

/* Margins of the check beyond the limits (VI_PANDA_Q_MARGIN_RAD, VI_PANDA_DQ_MARGIN_FACTOR), the limits
 * themselves and which check a state failed (vi_limit, CtrlStatus.BadLimit): declared once, in
 * tools/varimp_tools/declared/panda.toml and the DBC's value tables, generated into these headers. */

/* VI_OK when every q is finite and within [q_min - margin, q_max + margin] and every |dq| finite and at most
 * VI_PANDA_DQ_MARGIN_FACTOR * dq_max; otherwise VI_E_NONFINITE or VI_E_RANGE with *joint_out (may be NULL) the
 * first offending joint, 0-based, and *limit_out (may be NULL) the check it failed (a vi_limit). Both are left
 * as they were when the state passes. */
int vi_arm_state_check(const vi_arm_limits *arm, const double q_rad[VI_PANDA_DOF], const double dq_rad_s[VI_PANDA_DOF],
                       int *joint_out, int *limit_out);
/* The same against the Panda's limits. */
int vi_panda_state_check(const double q_rad[VI_PANDA_DOF], const double dq_rad_s[VI_PANDA_DOF], int *joint_out,
                         int *limit_out);

#ifdef __cplusplus
}
#endif
#endif
