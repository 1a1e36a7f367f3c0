/* Task-geometry-consistent Cartesian impedance of paper 1 (eqs. 24-25) with a nullspace posture term:
 *
 *   e   = [p_d - p; o]          o = r sin(theta) of R_d R^T (robot/panda_kinematics.h)
 *   F   = F_ff + D (v_d - J dq) + K e
 *   tau = J^T F + (I - J^T J#^T) (k_ns (q_ns - q) - d_ns dq),   J# = J^T (J J^T + lambda^2 I)^-1
 *
 * Eq. 25, the controller paper 1 ran, is v_d = 0 and F_ff = 0: F = -D J dq + K e. Eq. 24 is the planner's v_d
 * and F_ff = Lambda(q) a_d + mu(q, dq) v_d (robot/panda_dynamics.h, vi_panda_task_feedforward).
 *
 * K and D are full 6x6 (translational block from the LQR/GMR, rotational from constant weights).
 * tau is on top of the robot's own gravity compensation, as the Panda takes it. Frames: O. */
#ifndef VI_CARTESIAN_IMPEDANCE_H
#define VI_CARTESIAN_IMPEDANCE_H

#ifdef __cplusplus
extern "C" {
#endif

typedef struct vi_impedance_params {
    double k_ns_Nm_rad;  /* nullspace posture stiffness */
    double d_ns_Nms_rad; /* nullspace posture damping */
    double q_ns_rad[7];  /* nullspace posture */
    double pinv_damping; /* lambda of the damped pseudo-inverse, >= 0 */
} vi_impedance_params;

typedef struct vi_impedance_input {
    double q_rad[7], dq_rad_s[7];
    double O_p_d_m[3];   /* desired TCP position */
    double O_R_d[9];     /* desired TCP orientation, row-major */
    double O_v_d[6];     /* desired TCP twist [m/s, rad/s] (eq. 25: 0) */
    double O_F_ff[6];    /* task feedforward [N, Nm] (eq. 24: Lambda a_d + mu v_d; eq. 25: 0) */
    double K[36], D[36]; /* 6x6 row-major: [N/m, N/rad; Nm/m, Nm/rad], damping likewise */
} vi_impedance_input;

typedef struct vi_impedance_output {
    double tau_Nm[7];        /* commanded joint torques (before the output chain) */
    double e[6];             /* [p_d - p [m]; o [rad]] */
    double v_err[6];         /* v_d - J dq */
    double O_F[6];           /* task wrench F_ff + D v_err + K e [N, Nm]: the control input at the TCP */
    double O_p_m[3], O_R[9]; /* current TCP pose */
    double O_J[42];          /* TCP Jacobian used, 6x7 row-major */
} vi_impedance_output;

/* VI_OK or VI_E_NONFINITE (a non-finite input; output zeroed). */
int vi_impedance_step(const vi_impedance_params *p, const vi_impedance_input *in, vi_impedance_output *out);

#ifdef __cplusplus
}
#endif
#endif
