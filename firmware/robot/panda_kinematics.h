/* Franka Emika Panda kinematics from the modified (Craig) DH table of Franka's documentation:
 * T_i = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(q_i) TransZ(d_i); flange 0.107 m along z7; the hand is
 * rotated -pi/4 about the flange z axis and the TCP lies 0.1034 m further along z.
 * Frames: O = robot base. Rotations are 3x3 row-major; the Jacobian is 6x7 row-major, linear rows
 * (m/s per rad/s) first, then angular rows (rad/s per rad/s), both in O. Pure functions, no allocation. */
#ifndef VI_PANDA_KINEMATICS_H
#define VI_PANDA_KINEMATICS_H

#ifdef __cplusplus
extern "C" {
#endif

#include "robot/panda_declared.h" /* VI_PANDA_DOF */

typedef enum { VI_PANDA_FLANGE = 0, VI_PANDA_TCP = 1 } vi_panda_frame;

/* Pose of the flange or TCP in O: position [m] and rotation O_R_frame. */
void vi_panda_fk(const double q_rad[VI_PANDA_DOF], vi_panda_frame frame, double O_p_m[3], double O_R[9]);

/* Geometric Jacobian of the flange or TCP point, expressed in O. */
void vi_panda_jacobian(const double q_rad[VI_PANDA_DOF], vi_panda_frame frame, double O_J[6 * VI_PANDA_DOF]);

/* Pose and Jacobian from one pass over the chain (what the 1 kHz loop needs each step). */
void vi_panda_fk_jacobian(const double q_rad[VI_PANDA_DOF], vi_panda_frame frame, double O_p_m[3], double O_R[9],
                          double O_J[6 * VI_PANDA_DOF]);

/* Frames of joints 1..7 in O (z is each joint's axis; joint i's frame is link i's frame): origins [m] and
 * rotations O_R_i, 3x3 row-major, one after the other. */
void vi_panda_joint_frames(const double q_rad[VI_PANDA_DOF], double O_p_joint_m[3 * VI_PANDA_DOF],
                           double O_R_joint[9 * VI_PANDA_DOF]);

/* Orientation error o = r sin(theta) of R_d R_e^T (paper 1): the axis r and angle theta that turn the
 * current orientation R_e into the desired R_d, both in O. o = 0 when they agree; |o| <= 1. */
void vi_orientation_error(const double O_R_d[9], const double O_R_e[9], double o[3]);

#ifdef __cplusplus
}
#endif
#endif
