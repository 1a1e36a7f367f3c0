/* The chain every joint torque command passes (libfranka's order): finite check, saturation at the
 * Panda's torque limits, torque-rate limit. A non-finite command latches VI_FAULT_NONFINITE_COMMAND;
 * from then on (and for any latched fault given by the caller) the chain outputs the safe command:
 * zero torque on top of the robot's gravity compensation, reached within the rate limit. */
#ifndef VI_OUTPUT_CHAIN_H
#define VI_OUTPUT_CHAIN_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct vi_output_chain_params {
    double tau_max_Nm[7]; /* |tau| limits (the Panda's: declared/panda.toml) */
    double rate_max_Nm_s; /* |d tau / dt| limit (the Panda's: declared/panda.toml) */
    double dt_s;          /* step [s] */
} vi_output_chain_params;

typedef struct vi_output_chain_state {
    double tau_prev_Nm[7]; /* last command sent */
    uint32_t faults;       /* latched VI_FAULT_* bits */
    uint32_t saturated;    /* steps in which a limit clipped the command */
} vi_output_chain_state;

/* The Panda's limits at dt (1 kHz: dt = 1e-3). */
void vi_output_chain_panda(vi_output_chain_params *p, double dt_s);

void vi_output_chain_init(vi_output_chain_state *s);

/* tau_out is finite and within both limits, always. fault_in (VI_FAULT_* from elsewhere) is latched too.
 * Returns VI_OK, or VI_E_NONFINITE when this command was not finite. */
int vi_output_chain_step(vi_output_chain_state *s, const vi_output_chain_params *p, const double tau_in_Nm[7],
                         uint32_t fault_in, double tau_out_Nm[7]);

/* Clears the latched faults (an explicit operator reset). */
void vi_output_chain_reset(vi_output_chain_state *s);

#ifdef __cplusplus
}
#endif
#endif
