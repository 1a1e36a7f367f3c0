/* Energy tank of paper 1 (eqs. 26-27, after Ferraguti et al. 2013), exact in discrete time.
 *
 * The tank stores the energy the damping dissipates and pays for the work of the time-varying part
 * K_v = K - K_c of the stiffness. Bookkeeping is done on the energy T itself, never on x_t = sqrt(2T),
 * so nothing divides by a vanishing tank state. Over one step of dt, with velocity error v~ = v_d - v
 * and pose error e = [p_ed; o_ed] (both 6-vectors, O frame):
 *
 *   dissipated  E_d = dt v~' D v~                       (>= 0), stored only up to T_u   (sigma, eq. 27)
 *   delivered   W_v = -dt (K_v e)' v~                   energy the varying stiffness takes from the tank
 *   if T - W_v < T_l and W_v > 0: the varying stiffness is cut for this step (omega = 0), W_v = 0
 *   T' = min(T - W_v + E_d, max(T_u, T))   inflow beyond T_u (dissipation, or energy the varying
 *                                          stiffness gives back) is spilled, not stored
 *
 * so T' = T + dissipated - delivered - spilled exactly; T never falls below T_l by the tank's own
 * doing and never rises above T_u (or above its initial level, if that was higher). */
#ifndef VI_ENERGY_TANK_H
#define VI_ENERGY_TANK_H

#ifdef __cplusplus
extern "C" {
#endif

typedef struct vi_tank_params {
    double T_low_J;  /* T_l: below it no energy is extracted (paper: 0.2 J) */
    double T_high_J; /* T_u: above it no dissipated energy is stored */
    double dt_s;     /* step [s] */
} vi_tank_params;

typedef struct vi_tank_state {
    double T_J;         /* tank energy */
    double stored_J;    /* total dissipated energy offered to the tank since init */
    double delivered_J; /* total energy delivered to the varying stiffness (negative: given back) */
    double spilled_J;   /* total inflow refused above T_u */
    unsigned long cuts; /* steps in which the varying stiffness was cut */
} vi_tank_state;

typedef struct vi_tank_input {
    double v_err[6];  /* v_d - v [m/s, rad/s] */
    double e[6];      /* [p_d - p; o_ed] [m, rad] */
    double D[36];     /* damping, 6x6 row-major */
    double K_var[36]; /* K - K_c, 6x6 row-major */
} vi_tank_input;

typedef struct vi_tank_output {
    int varying_on;     /* 1: apply K_c + K_var this step; 0: K_c only */
    double stored_J;    /* dissipation offered this step (spilled_J of it was refused) */
    double delivered_J; /* this step; negative when the varying stiffness gave energy back */
    double spilled_J;   /* this step */
} vi_tank_output;

/* VI_OK or VI_E_ARG (0 <= T_l < T_u, dt > 0, T0 finite and >= 0 required). */
int vi_tank_init(vi_tank_state *s, const vi_tank_params *p, double T0_J);

/* One step. VI_OK; VI_E_NONFINITE leaves the state unchanged and turns the varying stiffness off. */
int vi_tank_step(vi_tank_state *s, const vi_tank_params *p, const vi_tank_input *in, vi_tank_output *out);

#ifdef __cplusplus
}
#endif
#endif
