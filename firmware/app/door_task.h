/* The door task of paper 1 (Section III): the state machine approach -> grasp -> open -> release -> done
 * and the circular trajectory planner, as a pure step over a fixed-size state.
 *
 * The controller knows the door only nominally: hinge (x, y) and handle height in O, radius R, axis -z,
 * closed handle at hinge + (0, -R), opening towards -x (sim_plant/door.hpp uses the same convention).
 * Opening follows the planned angle theta_d(tau) = theta_target * s(tau / T_open), s the quintic
 * 10 s^3 - 15 s^4 + 6 s^5, on the circle p_d = hinge + R (-sin theta_d, -cos theta_d, 0) at the handle
 * height, the hand turning with the door: R_d = Rz(-theta_d) R_0. The planner's clock tau stops while
 * |p - p_d| > max_error (paper 1: 5 cm), so a door held back is not pulled harder and harder. The GMR is
 * frozen while the end effector stands still (|v| < still_speed), as in paper 1, Fig. 5c. */
#ifndef VI_DOOR_TASK_H
#define VI_DOOR_TASK_H

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { VI_DOOR_APPROACH = 0, VI_DOOR_GRASP, VI_DOOR_OPEN, VI_DOOR_RELEASE, VI_DOOR_DONE } vi_door_phase;

typedef struct vi_door_task_params {
    double hinge_m[2], handle_z_m, radius_m;   /* nominal door */
    double target_rad, open_s;                 /* opening angle and planned duration */
    double max_error_m;                        /* planner pauses above this tracking error (0.05) */
    double still_speed_m_s;                    /* GMR frozen below this TCP speed */
    double reach_m, settle_s;                  /* approach done: within reach_m and still for settle_s;
                                                  open done: planned angle reached and still for settle_s */
    double grasp_s, release_s;                 /* time to close and to open the gripper */
    double approach_speed_m_s;                 /* approach: the target moves towards the handle at this speed */
    double dt_s;
} vi_door_task_params;

typedef struct vi_door_task_state {
    vi_door_phase phase;
    double phase_s;            /* time in the current phase */
    double tau_s;              /* planner clock (open) */
    double settle_s;           /* time close and still (approach) */
    double O_R0[9];            /* hand orientation at the start */
    double O_p_target_m[3];    /* approach: the moving target */
    double theta_d_rad;
} vi_door_task_state;

typedef struct vi_door_task_output {
    double O_p_d_m[3], O_R_d[9], O_v_d[6];
    double theta_d_rad;
    int gmr_frozen;
    int planner_paused;        /* the 5 cm rule held the planner this step */
} vi_door_task_output;

/* Starts at the TCP pose (p, R); VI_E_ARG on a bad parameter (R > 0, T_open > 0, dt > 0, ...). */
int vi_door_task_init(vi_door_task_state *s, const vi_door_task_params *p, const double O_p_m[3], const double O_R[9]);
/* One step from the measured TCP position and linear velocity. */
void vi_door_task_step(vi_door_task_state *s, const vi_door_task_params *p, const double O_p_m[3], const double O_v_m_s[3],
                       vi_door_task_output *out);
/* Handle position of the nominal door at angle theta. */
void vi_door_handle(const vi_door_task_params *p, double theta_rad, double O_p_m[3]);

#ifdef __cplusplus
}
#endif
#endif
