/* Gaussian Mixture Regression of paper 1 (eqs. 11-13): K components over the joint vector
 * [input; output]; the output is the vectorised lower Cholesky factor of the CDS, row-wise
 * (L11 L21 L22 L31 L32 L33), rebuilt as CDS = L L^T.
 *
 *   h_k(x) = pi_k N(x; mu_x,k, S_xx,k) / sum_j pi_j N(x; mu_x,j, S_xx,j)      (log-sum-exp, max-shifted)
 *   y(x)   = sum_k h_k (mu_y,k + S_yx,k S_xx,k^-1 (x - mu_x,k))
 *
 * Far from the data each component's conditional mean is affine in x, so a diagonal entry of L may
 * reach zero or change sign: L_ii is floored at l_diag_min, then the eigenvalues of L L^T are held in
 * [lambda_max / cond_max, eig_max] so the CDS stays SPD with a bounded condition number.
 * vi_gmr_init validates the parameters and precomputes every inverse and log-determinant; vi_gmr_cds
 * only multiplies and adds. No allocation. */
#ifndef VI_GMR_H
#define VI_GMR_H

#ifdef __cplusplus
extern "C" {
#endif

enum { VI_GMR_MAX_COMPONENTS = 16, VI_GMR_MAX_INPUT = 6, VI_GMR_OUTPUT = 6 };
enum { VI_GMR_MAX_JOINT = VI_GMR_MAX_INPUT + VI_GMR_OUTPUT };

typedef struct vi_gmr_params {
    int components;                                       /* K, 1..VI_GMR_MAX_COMPONENTS */
    int input_dim;                                        /* 1..VI_GMR_MAX_INPUT (e.g. 3: TCP position in O [m]) */
    double weight[VI_GMR_MAX_COMPONENTS];                 /* pi_k, sum 1 */
    double mean[VI_GMR_MAX_COMPONENTS][VI_GMR_MAX_JOINT]; /* [mu_x; mu_y] */
    double cov[VI_GMR_MAX_COMPONENTS][VI_GMR_MAX_JOINT * VI_GMR_MAX_JOINT]; /* row-major, (din+6)^2 used */
    double l_diag_min;                                                      /* floor of L_ii, > 0 */
    double cond_max; /* largest condition number of the CDS, >= 1 */
    double eig_max;  /* largest CDS eigenvalue, > 0 */
} vi_gmr_params;

typedef struct vi_gmr_model {
    int components, input_dim;
    double l_diag_min, cond_max, eig_max;
    double log_norm[VI_GMR_MAX_COMPONENTS]; /* log pi_k - log det(S_xx,k)/2 - din log(2 pi)/2 */
    double mu_x[VI_GMR_MAX_COMPONENTS][VI_GMR_MAX_INPUT];
    double mu_y[VI_GMR_MAX_COMPONENTS][VI_GMR_OUTPUT];
    double sxx_inv[VI_GMR_MAX_COMPONENTS][VI_GMR_MAX_INPUT * VI_GMR_MAX_INPUT]; /* row-major din x din */
    double regress[VI_GMR_MAX_COMPONENTS][VI_GMR_OUTPUT * VI_GMR_MAX_INPUT];    /* S_yx S_xx^-1, 6 x din */
} vi_gmr_model;

/* Validates p and precomputes the model. VI_OK, or VI_E_ARG (dimensions, floors), VI_E_NONFINITE,
 * VI_E_RANGE (a weight <= 0, weights not summing to 1 within 1e-9, a covariance not symmetric or not
 * SPD). *bad_component (may be NULL) names the 0-based component at fault, -1 for none. */
int vi_gmr_init(vi_gmr_model *m, const vi_gmr_params *p, int *bad_component);

/* CDS (3x3 row-major, SPD) at input x[input_dim]; h_out (may be NULL) gets the K weights h_k(x).
 * VI_OK or VI_E_NONFINITE (x not finite; CDS untouched). */
int vi_gmr_cds(const vi_gmr_model *m, const double *x, double cds[9], double *h_out);

/* The raw regression y(x) (vectorised L before any floor), for tests against a reference GMR. */
int vi_gmr_regress(const vi_gmr_model *m, const double *x, double y[VI_GMR_OUTPUT]);

#ifdef __cplusplus
}
#endif
#endif
