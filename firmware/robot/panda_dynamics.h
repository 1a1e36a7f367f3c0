/* Franka Emika Panda rigid-body inertia: the joint-space mass matrix M(q) and the Cartesian inertia
 * Lambda(q) = (J M^-1 J^T)^-1 at the flange or TCP (what libfranka's model.mass() and the operational-space
 * formulation give). Link masses, COMs and inertias are the identified values of Gaz et al. (RA-L 2019, as in
 * franka_ros and sim_plant/models/panda.urdf), link 7 merged with the hand and fingers. Gravity is not here:
 * the robot compensates it itself. Frames as in panda_kinematics.h; matrices row-major. Pure, no allocation. */
#ifndef VI_PANDA_DYNAMICS_H
#define VI_PANDA_DYNAMICS_H

#include "robot/panda_kinematics.h"

#ifdef __cplusplus
extern "C" {
#endif

/* M(q), 7x7 [kg m^2], symmetric positive definite. */
void vi_panda_mass_matrix(const double q_rad[VI_PANDA_DOF], double M[VI_PANDA_DOF * VI_PANDA_DOF]);

/* Lambda(q), 6x6, linear rows and columns first: [kg] block, [kg m] coupling, [kg m^2] rotational block, in O.
 * Its translational 3x3 block is the inertia the hand feels when the orientation is held.
 * VI_OK, or VI_E_ARG at a singular configuration (J M^-1 J^T not invertible; Lambda is then left zero). */
int vi_panda_cartesian_inertia(const double q_rad[VI_PANDA_DOF], vi_panda_frame frame, double Lambda[36]);

/* Paper 1's feedforward of the full task-geometry-consistent impedance (eq. 24): F_ff = Lambda(q) a_d +
 * mu(q, dq) v_d [N, Nm] for the desired twist v_d and its rate a_d at the frame (O, linear first). For the
 * redundant Panda, eq. 21's J^-1 is the dynamically consistent inverse Jbar = M^-1 J^T Lambda, so
 *   mu(q, dq) v_d = Lambda (J M^-1 C(q, dq) - Jdot) Jbar v_d,
 * with C the Christoffel form of the Coriolis matrix, (C w)_i = 1/2 [(d_dq M) w + (d_w M) dq - grad_q(dq^T M w)]_i,
 * and Jdot = d_dq J, every derivative of M and J a central difference (step 1e-6 rad along the direction): 20 mass
 * matrices and 2 Jacobians a call. VI_OK, or VI_E_ARG at a singular configuration (F_ff zero). */
int vi_panda_task_feedforward(const double q_rad[VI_PANDA_DOF], const double dq_rad_s[VI_PANDA_DOF],
                              vi_panda_frame frame, const double v_d[6], const double a_d[6], double F_ff[6]);

#ifdef __cplusplus
}
#endif
#endif
