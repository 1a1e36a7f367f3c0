/* The controller's door mode (paper 1) as one pure unit, the same on a host and on a microcontroller:
 * init at the start posture from the configured parameters, the loaded GMR model and the solved LQR
 * table; then per joint state: TCP pose and velocity (FK, Jacobian) -> the door planner (door_task.h) ->
 * the impedance step (door_step.h). No allocation, no I/O; the last step's outputs are kept in the
 * mode (they are large: out of the caller's stack frame). */
#ifndef VI_DOOR_MODE_H
#define VI_DOOR_MODE_H

#include <stdint.h>

#include "core/door_step.h"
#include "core/door_task.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct vi_door_mode_config {
    vi_door_params door;           /* as configured; K_c's rotational part, impedance, tank dt and chain set by init */
    vi_door_task_params task;      /* the nominal door and the planner (dt set by init) */
    double K_c_N_m[9];             /* K_c's translational 3x3 (its rotational part: the LQR's at q_rot / r) */
    double tank_T0_J;              /* the tank's energy at start */
    vi_impedance_params impedance; /* nullspace gains; the posture is set to the start posture */
    double dt_s;                   /* control step (VI_CONTROL_PERIOD_S) */
} vi_door_mode_config;

typedef struct vi_door_mode {
    vi_door_params door_p;
    vi_door_state door_s;
    vi_door_task_params task_p;
    vi_door_task_state task_s;
    vi_door_task_output task; /* the last step's planner output */
    vi_door_output out;       /* the last step's impedance output */
} vi_door_mode;

/* VI_OK, or VI_E_ARG with *why naming what is wrong (a static string). gmr: NULL in Case 3. */
int vi_door_mode_init(vi_door_mode *m, const vi_door_mode_config *c, const vi_gmr_model *gmr, const vi_lqr_table *lqr,
                      const double q_rad[7], const char **why);
/* One control step; the torques are m->out.tau_Nm. Returns vi_door_step's code. */
int vi_door_mode_step(vi_door_mode *m, const double q_rad[7], const double dq_rad_s[7], uint32_t faults_in);

#ifdef __cplusplus
}
#endif
#endif
