/* The laws of paper 2 for a robot guided by a human in contact with an unknown environment, in
 * n = 3 Cartesian directions (translation of the TCP, O frame). Each is a pure step over its state:
 *
 *  - admittance reference (eq. 5, backward differences): M xr'' + B xr' = f_h, i.e.
 *      x_r(t) = [dt^2 f_h - M x_r(t-2dt) + (B dt + 2M) x_r(t-dt)] (M + B dt)^-1
 *  - control off: u = 0
 *  - velocity-based baseline (eq. 24): u_j = -min(a_j exp(-b_j |x'_j|), c_j) x'_j
 *  - adaptive impedance learning (eqs. 11-12), e = x - x_r, explicit Euler at dt:
 *      u = -K^ x - K^_v x' - k^_p - K_e e',  K^' = e' x^T A_f,  K^_v' = e' x'^T A_d,  k^_p' = A_c e'
 *  - iterative impedance learning (eqs. 20-21): u_i = -K^_i x_i - K^_v,i x'_i - k^_p,i - K_e e'_i with the
 *    current iteration's gains (eq. 20), each step's term added before the command reads them:
 *    K^_i = K^_(i-1) + e'_i x_i^T A Lambda for t in [0, T_i] and K^_i = K^_(i-1) on (T_i, T_bar] (eq. 21);
 *    Lambda = diag(lambda_j) with lambda_j = 1/|v_j| if |v_j| >= mu, else 1/(|v_j| + eta) (the guard
 *    against v -> 0). T_i is known only afterwards: paper 2 takes it as the moment the hand came to rest,
 *    found once it has stood still for the prescribed time, so vi_ilc_end_iteration takes back the terms
 *    of the still steps since T_i (kept in a ring of hold_steps steps; exact up to rounding) and nothing is
 *    learned until the next iteration begins.
 *    The profile is indexed either by time t (eq. 21 as written) or by the path length travelled since the
 *    iteration began, s = int |x'| dt, with nodes every path_step_m: the space domain in which paper 2
 *    proves eq. 21 (Appendix 2). Why both: a human never repeats a pass in the same time, so a
 *    time-indexed profile meets a spatially periodic field at a different place each pass (a 5 % longer
 *    pass shifts the end of a 31 cm circle by 1.5 cm, about the wavelength of paper 2's field); indexed by
 *    path, node j always sits at the same place. The gains between nodes are read by linear interpolation
 *    (hat functions phi_j), and a step from s0 to s1 adds eq. 21's term to every node it passes, weighted
 *    by int_s0^s1 phi_j ds / path_step_m (node 0, a half hat, twice that): over a pass every node gets
 *    exactly one term at any speed, none is skipped or doubled, and nothing is learned standing still.
 *
 * Positions x are relative to the task origin the caller chooses (the field's rest position); u is the
 * force on the TCP [N] on top of gravity compensation; the learned disturbance is d^ = K^ x + K^_v x' + k^_p.
 *
 * Eq. 24 is implemented as printed, min{a e^(-b |v|), c}: the damping is c up to |v| = ln(a / c) / b (0.77,
 * 1.15, 0.23 and 0.60 m/s for V-A, V-B, VI-A and VI-B's values, above every task speed here) and falls towards 0
 * beyond. Paper 2's discussion speaks of a damping "within [C', A']", which only max{a e^(-b |v|), c} gives (a at
 * rest, c at speed); we keep the equation, the law's definition, and say so: at the tasks' 0.03-0.07 m/s the max
 * reading would be a 400-430 Ns/m damper (V-A), 80 times the transparent base.
 *
 * Parameters per experiment (firmware/app/configs/paper2/<set>_<law>.toml; tests/py/test_ctrl_config.py holds them to
 * this table, tests/bus/test_paper_parameters.py measures the two reasons):
 *   experiment (set)          law        paper                                   used                      why
 *   V-A field_nonrep, V-C     velocity   a 500, b 3, c 50                        as stated
 *                             adaptive   K_e 0.1, A_f 0.5, A_d 1, A_c 0.05       VI-A's: K_e 150,          Section V's
 * are the H-MAN's: on the (the H-MAN's)                           A_f = A_d = A_c = 1000    Panda they learn nothing of
 * the field
 *                                                                                                          (|d^ - d| /
 * |d| ~100 %) V-B field_rep, V-C        velocity   a 500, b 2, c 100                       as stated ilc        K_e
 * 0.1, A 1, A_v = A_p 0.05, eta 1,    VI-B's K_e, A, A_v, eta,  the H-MAN's, as above; A_p as VI-B; mu 0.01, T_bar 24 s
 * (the H-MAN's)       mu; A_p 3.5; T_bar 24 s   T_bar is set by the task's duration VI-A carving              velocity
 * a 200, b 10, c 20                       as stated adaptive   K_e 150, A_f = A_d = A_c = 1000         as stated VI-B
 * grinding             velocity   a 200, b 5, c 10                        as stated ilc        K_e 200, A = A_v 100,
 * A_p 350,          A_p 3.5, the rest as      350 diverges within the first pass: eta 0.001, mu 0.005, T_bar 8 s stated
 * the k^_p term is a damper of A_p lambda
 *                                                                                                          <= A_p / eta
 * = 350,000 Ns/m on e' in the iteration, above the ~2 m / dt = 8,000-22,000 Ns/m a 1 kHz step takes */
#ifndef VI_GUIDED_LAWS_H
#define VI_GUIDED_LAWS_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

enum { VI_GUIDED_DIM = 3 };

/* ---- admittance reference (eq. 5) ---- */
typedef struct vi_admittance_params {
    double M_kg[VI_GUIDED_DIM];   /* diagonal of M */
    double B_Ns_m[VI_GUIDED_DIM]; /* diagonal of B */
    double dt_s;
} vi_admittance_params;
typedef struct vi_admittance_state {
    double x_r1[VI_GUIDED_DIM], x_r2[VI_GUIDED_DIM]; /* x_r(t - dt), x_r(t - 2 dt) */
} vi_admittance_state;
/* Starts at x0 moving at v0 (NULL: at rest). */
int vi_admittance_init(vi_admittance_state *s, const vi_admittance_params *p, const double x0_m[VI_GUIDED_DIM],
                       const double v0_m_s[VI_GUIDED_DIM]);
/* x_r(t) and x_r'(t) = (x_r(t) - x_r(t - dt)) / dt from the human force f_h [N], with M = diag(p->M_kg). */
int vi_admittance_step(vi_admittance_state *s, const vi_admittance_params *p, const double f_h_N[VI_GUIDED_DIM],
                       double x_r_m[VI_GUIDED_DIM], double dx_r_m_s[VI_GUIDED_DIM]);
/* The same with this step's full SPD inertia M [kg] (3x3 row-major; paper 2's M is the robot's own,
 * state-dependent inertia): x_r(t) = (M + B dt)^-1 [dt^2 f_h - M x_r(t-2dt) + (B dt + 2M) x_r(t-dt)].
 * VI_E_NONFINITE on NaN/Inf input, VI_E_ARG when M + B dt is not positive definite (state unchanged). */
int vi_admittance_step_inertia(vi_admittance_state *s, const vi_admittance_params *p,
                               const double M_kg[VI_GUIDED_DIM * VI_GUIDED_DIM], const double f_h_N[VI_GUIDED_DIM],
                               double x_r_m[VI_GUIDED_DIM], double dx_r_m_s[VI_GUIDED_DIM]);

/* ---- velocity-based baseline (eq. 24) ---- */
typedef struct vi_velocity_law_params {
    double a[VI_GUIDED_DIM], b[VI_GUIDED_DIM], c[VI_GUIDED_DIM]; /* [Ns/m], [s/m], [Ns/m], all > 0 */
} vi_velocity_law_params;
int vi_velocity_law_step(const vi_velocity_law_params *p, const double dx_m_s[VI_GUIDED_DIM],
                         double u_N[VI_GUIDED_DIM]);

/* ---- adaptive impedance learning (eqs. 11-12) ---- */
typedef struct vi_adaptive_params {
    double A_f[VI_GUIDED_DIM], A_d[VI_GUIDED_DIM], A_c[VI_GUIDED_DIM]; /* diagonal learning rates */
    double K_e[VI_GUIDED_DIM];                                         /* diagonal assistive damping [Ns/m] */
    double dt_s;
} vi_adaptive_params;
typedef struct vi_guided_gains {
    double K[VI_GUIDED_DIM * VI_GUIDED_DIM];   /* K^ [N/m], row-major */
    double K_v[VI_GUIDED_DIM * VI_GUIDED_DIM]; /* K^_v [Ns/m], row-major */
    double k_p[VI_GUIDED_DIM];                 /* k^_p [N] */
} vi_guided_gains;
typedef struct vi_guided_input {
    double x_m[VI_GUIDED_DIM], dx_m_s[VI_GUIDED_DIM];     /* TCP position (task origin) and velocity */
    double x_r_m[VI_GUIDED_DIM], dx_r_m_s[VI_GUIDED_DIM]; /* reference and its velocity (eq. 5) */
} vi_guided_input;
typedef struct vi_guided_output {
    double u_N[VI_GUIDED_DIM];     /* command force */
    double d_hat_N[VI_GUIDED_DIM]; /* learned disturbance K^ x + K^_v x' + k^_p (eq. 26) */
} vi_guided_output;
int vi_adaptive_init(vi_guided_gains *s, const vi_guided_gains *initial); /* initial NULL: zero */
int vi_adaptive_step(vi_guided_gains *s, const vi_adaptive_params *p, const vi_guided_input *in, vi_guided_output *out);

/* ---- iterative impedance learning (eqs. 20-21) ---- */
typedef struct vi_ilc_params {
    double A[VI_GUIDED_DIM], A_v[VI_GUIDED_DIM], A_p[VI_GUIDED_DIM]; /* diagonal learning rates */
    double K_e[VI_GUIDED_DIM];                                       /* diagonal assistive damping */
    double eta_m_s, mu_m_s;                                          /* the lambda guard, > 0 */
    double T_bar_s, dt_s;                                            /* max iteration period, step */
    double path_step_m; /* 0: profile indexed by time; > 0: by path length, one sample per path_step_m */
    double path_max_m;  /* path indexing: the longest path learned per iteration (sizes the profile) */
    size_t hold_steps;  /* the longest still spell vi_ilc_end_iteration can take back [steps] (0: none) */
} vi_ilc_params;
typedef struct vi_ilc_term { /* one step's eq. 21 term, kept to take it back */
    double de[VI_GUIDED_DIM], x[VI_GUIDED_DIM], dx[VI_GUIDED_DIM], lambda[VI_GUIDED_DIM];
    double s0_m, s1_m; /* path indexing: the step's path interval */
    size_t k;          /* time indexing: the step's sample */
    int learned;       /* 0: the step added no term (past T_bar or path_max): nothing to take back */
} vi_ilc_term;
typedef struct vi_ilc_state {
    vi_guided_gains *profile; /* T_bar / dt + 1 (time) or path_max / path_step + 1 (path) samples */
    size_t samples;           /* profile length */
    size_t k;                 /* step within the current iteration (t = k dt) */
    double path_m;            /* path length travelled within the current iteration */
    unsigned iteration;       /* iterations begun */
    int ended;                /* the iteration's end was found: hold the gains until the next begins */
    vi_ilc_term *ring;        /* the last hold_steps steps of this iteration (their terms, or none) */
    size_t ring_next, ring_count;
} vi_ilc_state;
/* The memory the ILC works in, the caller's: static arrays on a microcontroller, the heap on a host
 * (vi_ilc_init). profile: at least vi_ilc_samples(p) entries; ring: at least p->hold_steps. */
typedef struct vi_ilc_storage {
    vi_guided_gains *profile;
    size_t profile_samples;
    vi_ilc_term *ring;
    size_t ring_steps;
} vi_ilc_storage;
/* The profile length p needs (T_bar / dt + 1 or path_max / path_step + 1), 0 for parameters out of range. */
size_t vi_ilc_samples(const vi_ilc_params *p);
/* Zeroes the storage and starts the ILC in it. VI_OK, VI_E_ARG (parameters), VI_E_RANGE (storage too small). */
int vi_ilc_init_in(vi_ilc_state *s, const vi_ilc_params *p, const vi_ilc_storage *mem);
/* Host only (firmware/laws/ilc_heap.c, not in the microcontroller build): the storage from the heap.
 * VI_OK, VI_E_ARG, VI_E_SYS (out of memory); vi_ilc_free gives it back. */
int vi_ilc_init(vi_ilc_state *s, const vi_ilc_params *p);
void vi_ilc_free(vi_ilc_state *s);
/* Starts iteration i + 1 at t = 0 (the caller detects iterations: paper 2, speed below a threshold). */
void vi_ilc_begin_iteration(vi_ilc_state *s);
/* The iteration ended at T_i, still_steps steps ago (the still spell the caller counted before it found the
 * end): takes back those steps' terms (eq. 21 holds K^_(i-1) on (T_i, T_bar]) and learns nothing more until
 * vi_ilc_begin_iteration. VI_E_RANGE when the ring held fewer steps (those it held are taken back). */
int vi_ilc_end_iteration(vi_ilc_state *s, const vi_ilc_params *p, size_t still_steps);
/* One step at t = k dt of the current iteration: eq. 21's term, then eq. 20's command with the gains that
 * include it; past T_bar (or past path_max) the last sample's gains hold, unlearned. */
int vi_ilc_step(vi_ilc_state *s, const vi_ilc_params *p, const vi_guided_input *in, vi_guided_output *out);

#ifdef __cplusplus
}
#endif
#endif
