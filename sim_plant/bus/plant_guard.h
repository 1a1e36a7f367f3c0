/* The simulated Panda's own safety, as one pure step per event (the shape of the controller's supervisor):
 * the torque-limit and torque-rate reflex, the command watchdog and the E-stop decide whether the arm is
 * braked and which PlantStatus fault bits latch. No clock, no I/O: steps k are the plant's simulated time.
 *
 *   event                                 effect
 *   command beyond a joint's torque limit refused (never applied), latches TORQUE_LIMIT
 *   command changing faster than          refused, latches TORQUE_RATE; the rate is taken against the last
 *     rate_max_Nm_s                         accepted command over the steps since it
 *   no accepted command for               brakes, latches WATCHDOG (counted from the first accepted command;
 *     watchdog_steps                        until then the arm is held, braked, with no fault)
 *   EmergencyStop Active = 1              brakes at once, latches ESTOP
 *   EmergencyStop Active = 0 while        the explicit reset: releases the brake, clears every latched bit
 *     braked                                (WATCHDOG, ESTOP, TORQUE_LIMIT, TORQUE_RATE) and restarts the
 *                                           watchdog at that step; while not braked it changes nothing
 * Commands keep being checked and accepted while braked (they are not applied), so the rate limit holds
 * across a release. */
#ifndef VI_PLANT_GUARD_H
#define VI_PLANT_GUARD_H

#include "protocol/varimp_codes.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { VI_PLANT_GUARD_MAX_JOINTS = 7 };

/* PlantStatus.Faults (vi_plant_fault: WATCHDOG, ESTOP, TORQUE_LIMIT, TORQUE_RATE): the DBC's value table,
 * generated into protocol/varimp_codes.h */

typedef struct vi_plant_guard_params {
    int dof;
    double tau_max_Nm[VI_PLANT_GUARD_MAX_JOINTS]; /* |tau_i| above this is refused [Nm] */
    double rate_max_Nm_s;                         /* the torque-rate limit [Nm/s] */
    double dt_s;                                  /* one plant step [s] */
    long watchdog_steps;                          /* steps without an accepted command that brake (>= 1) */
} vi_plant_guard_params;

typedef struct vi_plant_guard_state {
    unsigned faults;                              /* latched vi_plant_fault bits */
    int braking;                                  /* 1: the joints are braked (commands not applied) */
    int started;                                  /* 1 after the first accepted command */
    long last_valid;                              /* step of the last accepted command */
    double tau_cmd_Nm[VI_PLANT_GUARD_MAX_JOINTS]; /* the last accepted command */
    long brake_step;                              /* first braked step, -1 never */
    long resets, commands, refused;
} vi_plant_guard_state;

void vi_plant_guard_init(vi_plant_guard_state *s);

/* A TorqueCommand at step k: 1 accepted, 0 refused (a fault bit latched). cmd_on: CmdMode 1 (else zero). */
int vi_plant_guard_command(vi_plant_guard_state *s, const vi_plant_guard_params *p, long k, const double *tau_Nm,
                           int cmd_on);
/* An EmergencyStop frame at step k. */
void vi_plant_guard_estop(vi_plant_guard_state *s, long k, int active);
/* The end of step k's wait for commands: the watchdog. */
void vi_plant_guard_tick(vi_plant_guard_state *s, const vi_plant_guard_params *p, long k);
/* 1 when the joints are held by the brake this step (braked, or no command yet). */
int vi_plant_guard_held(const vi_plant_guard_state *s);
/* The torque the motors apply this step [Nm]: 0 when held, else the last accepted command. */
void vi_plant_guard_torque(const vi_plant_guard_state *s, const vi_plant_guard_params *p, double *tau_Nm);

#ifdef __cplusplus
}
#endif
#endif
