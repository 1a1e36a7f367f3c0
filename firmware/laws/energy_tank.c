#include "laws/energy_tank.h"

#include <math.h>

#include "common/vi_error.h"

int vi_tank_init(vi_tank_state *s, const vi_tank_params *p, double T0_J)
{
    if (!s || !p || !(p->T_low_J >= 0.0) || !(p->T_high_J > p->T_low_J) || !isfinite(p->T_high_J) || !(p->dt_s > 0.0) ||
        !isfinite(p->dt_s) || !(T0_J >= 0.0) || !isfinite(T0_J))
        return VI_E_ARG;
    *s = (vi_tank_state){.T_J = T0_J};
    return VI_OK;
}

/* x' M y for 6-vectors and a row-major 6x6 M */
static double quad6(const double *x, const double *M, const double *y)
{
    double acc = 0.0;
    for (int i = 0; i < 6; ++i) {
        double row = 0.0;
        for (int j = 0; j < 6; ++j) row += M[6 * i + j] * y[j];
        acc += x[i] * row;
    }
    return acc;
}

int vi_tank_step(vi_tank_state *s, const vi_tank_params *p, const vi_tank_input *in, vi_tank_output *out)
{
    const double dissipation_W = quad6(in->v_err, in->D, in->v_err);
    /* delivered power = -(K_v e)' v~ = -v~' K_v e */
    const double delivered_W = -quad6(in->v_err, in->K_var, in->e);
    out->varying_on = 0;
    out->stored_J = out->delivered_J = out->spilled_J = 0.0;
    if (!isfinite(dissipation_W) || !isfinite(delivered_W)) return VI_E_NONFINITE;

    double W_v = p->dt_s * delivered_W;
    out->varying_on = 1;
    if (W_v > 0.0 && s->T_J - W_v < p->T_low_J) {
        out->varying_on = 0;
        W_v = 0.0;
        s->cuts++;
    }
    const double E_d = p->dt_s * fmax(dissipation_W, 0.0); /* D is PSD; rounding may give -0 */
    const double wanted = s->T_J - W_v + E_d;
    const double T_new = fmin(wanted, fmax(p->T_high_J, s->T_J));
    const double spilled = wanted - T_new; /* inflow refused above T_u */
    s->T_J = T_new;
    s->stored_J += E_d;
    s->delivered_J += W_v;
    s->spilled_J += spilled;
    out->stored_J = E_d;
    out->delivered_J = W_v;
    out->spilled_J = spilled;
    return VI_OK;
}
