/* The door task of paper 1 (Section III): the state machine approach -> grasp -> open -> release -> done
 * and the circular trajectory planner, as a pure step over a fixed-size state.
 *
 * The controller knows the door only nominally: hinge (x, y) and handle height in O, radius R, axis -z,
 * closed handle at hinge + (0, -R), opening towards -x (sim_plant/scene/door.hpp uses the same convention).
 * Opening follows the planned angle theta_d(tau) = theta_target * s(tau / T_open), s the quintic
 * 10 s^3 - 15 s^4 + 6 s^5, on the circle p_d = hinge + R (-sin theta_d, -cos theta_d, 0) at the handle
 * height, the hand turning with the door: R_d = Rz(-theta_d) R_0. The desired twist and its rate follow from
 * theta_d' and theta_d'' (the quintic's, zero while the planner waits). The planner's clock tau stops while
 * |p - p_d| > max_error (paper 1: 5 cm), so a door held back is not pulled harder and harder. The GMR is
 * frozen while the end effector stands still (|v| < still_speed), as in paper 1, Fig. 5c.
 *
 * Hinge estimate (estimate_hinge, not in paper 1, whose planner keeps its nominal circle): the real hinge may
 * sit centimetres off the nominal one, and a fixed circle then opens the real door to another angle (a 3 cm
 * offset on a 0.2 m door: 47 deg for a planned 60). The hand is held on the real door's arc by the compliance
 * along the panel, so its measured path is that arc: a least-squares circle fit (Kasa: x^2 + y^2 + D x + E y
 * + F = 0, nine running sums, fixed memory) of the path gives the hinge once the hand has moved estimate_arc_m
 * from the grasp, and the planner's circle moves to it with time constant estimate_tau_s, through the grasp
 * point h0: p_d = c + |h0 - c| Rz(-theta_d) (h0 - c) / |h0 - c|. A fit more than max_hinge_shift_m off the
 * nominal hinge is not used. With the hinge known the door's angle is measured too, and a door that lags its
 * plan at the end (a closing spring against the hand's finite stiffness) is led on at 0.1 rad/s, at most
 * 0.35 rad past the plan, until it is within 0.005 rad of the target. */
#ifndef VI_DOOR_TASK_H
#define VI_DOOR_TASK_H

#include "protocol/varimp_codes.h"

#ifdef __cplusplus
extern "C" {
#endif

/* vi_door_phase (VI_DOOR_APPROACH .. VI_DOOR_DONE): the DBC's CtrlStatus.State table - 1 (protocol/varimp_codes.h) */

typedef struct vi_door_task_params {
    double hinge_m[2], handle_z_m, radius_m; /* nominal door */
    double target_rad, open_s;               /* opening angle and planned duration */
    double max_error_m;                      /* planner pauses above this tracking error (0.05) */
    double still_speed_m_s;                  /* GMR frozen below this TCP speed */
    double reach_m, settle_s;                /* approach done: within reach_m and still for settle_s;
                                                open done: planned angle reached and still for settle_s */
    double grasp_s, release_s;               /* time to close and to open the gripper */
    double approach_speed_m_s;               /* approach: the target moves towards the handle at this speed */
    double dt_s;
    int estimate_hinge;       /* 1: re-centre the planned circle on the fitted hinge */
    double estimate_arc_m;    /* the fit is used once the hand is this far from the grasp */
    double estimate_tau_s;    /* time constant of the planner's hinge towards the fit */
    double max_hinge_shift_m; /* fits further than this from the nominal hinge are ignored */
} vi_door_task_params;

typedef struct vi_door_task_state {
    vi_door_phase phase;
    double phase_s;         /* time in the current phase */
    double tau_s;           /* planner clock (open) */
    double settle_s;        /* time close and still (approach) */
    double O_R0[9];         /* hand orientation at the start */
    double O_p_target_m[3]; /* approach: the moving target */
    double theta_d_rad;
    double O_h0_m[2];     /* the grasp point (the hand at the start of the opening) */
    double O_hinge_m[2];  /* the planner's hinge: nominal, then following the fit */
    double fit_sum[9];    /* Kasa fit sums about h0: x2 xy y2 x y n xz yz z, z = x^2 + y^2 */
    double fit_last_m[2]; /* the last point added (one per mm of path) */
    double fit_m[2];      /* the latest usable fit's hinge in O */
    int fit_used;         /* the fit has taken over */
} vi_door_task_state;

typedef struct vi_door_task_output {
    double O_p_d_m[3], O_R_d[9], O_v_d[6], O_a_d[6]; /* desired pose, twist, and the twist's rate [m/s^2, rad/s^2] */
    double theta_d_rad;
    int gmr_frozen;
    int planner_paused; /* the 5 cm rule held the planner this step */
} vi_door_task_output;

/* Starts at the TCP pose (p, R); VI_E_ARG on a bad parameter (R > 0, T_open > 0, dt > 0, ...). */
int vi_door_task_init(vi_door_task_state *s, const vi_door_task_params *p, const double O_p_m[3], const double O_R[9]);
/* One step from the measured TCP position and linear velocity. */
void vi_door_task_step(vi_door_task_state *s, const vi_door_task_params *p, const double O_p_m[3],
                       const double O_v_m_s[3], vi_door_task_output *out);
/* Handle position of the nominal door at angle theta. */
void vi_door_handle(const vi_door_task_params *p, double theta_rad, double O_p_m[3]);
/* Least-squares circle through the points whose Kasa sums are given: centre relative to the sums' origin and
 * radius; 0 when the points do not fix a circle (too few, or on a line). */
int vi_circle_fit(const double sum[9], double centre_m[2], double *radius_m);

#ifdef __cplusplus
}
#endif
#endif
