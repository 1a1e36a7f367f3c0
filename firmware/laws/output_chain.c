#include "laws/output_chain.h"

#include <math.h>
#include <string.h>

#include "common/vi_error.h"
#include "common/vi_faults.h"
#include "common/vi_finite.h"
#include "robot/panda_declared.h"

void vi_output_chain_panda(vi_output_chain_params *p, double dt_s)
{
    static const double limits[VI_PANDA_DOF] = VI_PANDA_TAU_MAX_NM_INIT;
    memcpy(p->tau_max_Nm, limits, sizeof limits);
    p->rate_max_Nm_s = VI_PANDA_TAU_RATE_MAX_NM_S;
    p->dt_s = dt_s;
}

void vi_output_chain_init(vi_output_chain_state *s) { memset(s, 0, sizeof *s); }

void vi_output_chain_reset(vi_output_chain_state *s) { s->faults = 0; }

static double clamp(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

int vi_output_chain_step(vi_output_chain_state *s, const vi_output_chain_params *p, const double tau_in_Nm[7],
                         uint32_t fault_in, double tau_out_Nm[7])
{
    const int rc = vi_all_finite(tau_in_Nm, 7) ? VI_OK : VI_E_NONFINITE;
    if (rc != VI_OK) s->faults |= VI_FAULT_NONFINITE_COMMAND;
    s->faults |= fault_in;
    const double step = p->rate_max_Nm_s * p->dt_s;
    int clipped = 0;
    for (int i = 0; i < 7; ++i) {
        const double want = s->faults ? 0.0 : tau_in_Nm[i];
        const double sat = clamp(want, -p->tau_max_Nm[i], p->tau_max_Nm[i]);
        const double out = clamp(sat, s->tau_prev_Nm[i] - step, s->tau_prev_Nm[i] + step);
        clipped |= (out != want);
        tau_out_Nm[i] = s->tau_prev_Nm[i] = out;
    }
    if (clipped && !s->faults) s->saturated++;
    return rc;
}
