#include "robot/panda_limits.h"

#include <math.h>

#include "common/vi_error.h"

const double VI_PANDA_Q_MIN_RAD[VI_PANDA_DOF] = VI_PANDA_Q_MIN_RAD_INIT;
const double VI_PANDA_Q_MAX_RAD[VI_PANDA_DOF] = VI_PANDA_Q_MAX_RAD_INIT;
const double VI_PANDA_DQ_MAX_RAD_S[VI_PANDA_DOF] = VI_PANDA_DQ_MAX_RAD_S_INIT;
const vi_arm_limits VI_ARM_LIMITS[VI_ARM_COUNT] = VI_ARM_LIMITS_INIT;

static int refuse(int rc, int joint, vi_limit limit, int *joint_out, int *limit_out)
{
    if (joint_out) *joint_out = joint;
    if (limit_out) *limit_out = (int)limit;
    return rc;
}

int vi_panda_state_check(const double q_rad[VI_PANDA_DOF], const double dq_rad_s[VI_PANDA_DOF], int *joint_out,
                         int *limit_out)
{
    return vi_arm_state_check(&VI_ARM_LIMITS[VI_ARM_PANDA], q_rad, dq_rad_s, joint_out, limit_out);
}

int vi_arm_state_check(const vi_arm_limits *arm, const double q_rad[VI_PANDA_DOF], const double dq_rad_s[VI_PANDA_DOF],
                       int *joint_out, int *limit_out)
{
    for (int i = 0; i < VI_PANDA_DOF; ++i) {
        if (!isfinite(q_rad[i])) return refuse(VI_E_NONFINITE, i, VI_LIMIT_NONFINITE, joint_out, limit_out);
        if (!isfinite(dq_rad_s[i])) return refuse(VI_E_NONFINITE, i, VI_LIMIT_NONFINITE, joint_out, limit_out);
        if (q_rad[i] < arm->q_min_rad[i] - arm->q_margin_rad)
            return refuse(VI_E_RANGE, i, VI_LIMIT_POSITION_LOW, joint_out, limit_out);
        if (q_rad[i] > arm->q_max_rad[i] + arm->q_margin_rad)
            return refuse(VI_E_RANGE, i, VI_LIMIT_POSITION_HIGH, joint_out, limit_out);
        if (fabs(dq_rad_s[i]) > arm->dq_margin_factor * arm->dq_max_rad_s[i])
            return refuse(VI_E_RANGE, i, VI_LIMIT_SPEED, joint_out, limit_out);
    }
    return VI_OK;
}
