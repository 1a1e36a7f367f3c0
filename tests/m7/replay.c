/* Target side of the Cortex-M7 check: replays every golden set through the core on the M7, compares each
 * output with the host's (bit-identical, or within TOL of its column's RMS scale) and measures the
 * instructions per call (SysTick under -icount) and the stack each set needs. One JSON line per set on
 * the semihosting console; exit status 0 only if every value is within tolerance. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "common/vi_error.h"
#include "protocol/cmac.h"
#include "protocol/frame_auth.h"
#include "protocol/varimp_frames.h"
#include "golden_data.h"
#include "semihost.h"
#include "startup.h"

/* Bounds, relative to each value's scale (scales()): 1e-12 for every stateless set and for the door
 * mode's replay; the guided mode integrates the human's force into its reference (eq. 5) and the laws'
 * gains integrate the tracking error (eqs. 11-12, 20-21), so a difference of one unit in the last place
 * (newlib's sin, cos, exp against glibc's: the libm set) stays in that state and accumulates over the
 * replay: 1e-9 for those sets (the first tenth of each replay shows the growth). */
#define TOL 1e-12
#define TOL_INTEGRATING 1e-9

typedef struct {
    const char *name;
    uint32_t calls, ticks_max;
    uint64_t ticks, values, identical;
    double max_err;       /* largest |got - want| / scale of the value's column */
    double max_err_early; /* the same over the first tenth of the calls (growth along a replay) */
    uint32_t early_calls;
    double tol; /* the set's bound on max_err */
    int rc;     /* a core call's error */
    uint32_t t0;
} set;

static uint64_t bits(double x)
{
    uint64_t b;
    memcpy(&b, &x, sizeof b);
    return b;
}

static void start(set *s, const char *name, uint32_t calls, double tol)
{
    memset(s, 0, sizeof *s);
    s->name = name;
    s->early_calls = calls / 10;
    s->tol = tol;
    vi_m7_paint_stack();
}

static void tic(set *s) { s->t0 = vi_m7_ticks(); }

static void toc(set *s)
{
    const uint32_t t = vi_m7_ticks_since(s->t0);
    s->ticks += t;
    s->calls++;
    if (t > s->ticks_max) s->ticks_max = t;
}

/* The scale an error is relative to: the RMS of the value's column over the set's rows, but at least 1e-3
 * of the largest column's (a column that is zero in exact arithmetic, e.g. a Jacobian entry, holds
 * rounding noise only: relative to itself any difference would look large). */
static void scales(const double *want, uint32_t rows, int width, double *scale)
{
    double top = 0.0;
    for (int j = 0; j < width; ++j) {
        double sum = 0.0;
        for (uint32_t r = 0; r < rows; ++r) sum += want[(size_t)r * width + j] * want[(size_t)r * width + j];
        scale[j] = sqrt(sum / rows);
        if (scale[j] > top) top = scale[j];
    }
    for (int j = 0; j < width; ++j)
        if (!(scale[j] >= 1e-3 * top)) scale[j] = top > 0.0 ? 1e-3 * top : 1.0;
}

static void compare(set *s, const double *got, const double *want, int n, const double *scale)
{
    for (int i = 0; i < n; ++i) {
        s->values++;
        if (bits(got[i]) == bits(want[i])) {
            s->identical++;
            continue;
        }
        double e = fabs(got[i] - want[i]) / scale[i];
        if (isnan(e)) e = INFINITY;
        if (e > s->max_err) s->max_err = e;
        if (s->calls <= s->early_calls && e > s->max_err_early) s->max_err_early = e;
    }
}

static int report(const set *s, double instructions_per_tick)
{
    const int pass = s->rc == VI_OK && s->max_err <= s->tol;
    vi_sh_write("{\"set\": \""), vi_sh_write(s->name), vi_sh_write("\", \"calls\": "), vi_sh_write_u64(s->calls);
    vi_sh_write(", \"ticks\": "), vi_sh_write_u64(s->ticks), vi_sh_write(", \"ticks_max\": "),
        vi_sh_write_u64(s->ticks_max);
    vi_sh_write(", \"instructions_per_tick_x1000\": "),
        vi_sh_write_u64((uint64_t)(instructions_per_tick * 1000.0 + 0.5));
    vi_sh_write(", \"values\": "), vi_sh_write_u64(s->values), vi_sh_write(", \"bit_identical\": "),
        vi_sh_write_u64(s->identical);
    vi_sh_write(", \"max_rel_err_bits\": \""), vi_sh_write_hex64(bits(s->max_err));
    vi_sh_write("\", \"max_rel_err_first_tenth_bits\": \""), vi_sh_write_hex64(bits(s->max_err_early));
    vi_sh_write("\", \"tolerance_bits\": \""), vi_sh_write_hex64(bits(s->tol)), vi_sh_write("\", \"stack_bytes\": ");
    vi_sh_write_u64(vi_m7_stack_used_bytes()), vi_sh_write(", \"rc\": "),
        vi_sh_write_u64((uint64_t)(s->rc < 0 ? -s->rc : s->rc));
    vi_sh_write(pass ? ", \"pass\": true}\n" : ", \"pass\": false}\n");
    return pass;
}

static vi_gmr_model gmr;
static vi_lqr_table lqr;
static vi_door_mode door;
static vi_guided_state guided;
static vi_guided_gains ilc_profile[GOLDEN_ILC_SAMPLES];
static vi_ilc_term ilc_ring[GOLDEN_ILC_HOLD];
static double scale[GOLDEN_IMP_IN > GOLDEN_FK_OUT ? GOLDEN_IMP_IN : GOLDEN_FK_OUT];

int main(void)
{
    vi_m7_ticks_start();
    const double ipt = vi_m7_instructions_per_tick();
    int ok = 1;
    set s;
    double y[GOLDEN_FK_OUT];

    start(&s, "libm", GOLDEN_LIBM_N,
          INFINITY); /* not a pass criterion: where newlib and glibc round differently, the sets below inherit it */
    scales(golden_libm_out, GOLDEN_LIBM_N, GOLDEN_LIBM_OUT, scale);
    for (int k = 0; k < GOLDEN_LIBM_N; ++k) {
        tic(&s), golden_libm(&golden_libm_in[2 * k], y), toc(&s);
        compare(&s, y, &golden_libm_out[GOLDEN_LIBM_OUT * k], GOLDEN_LIBM_OUT, scale);
    }
    report(&s, ipt);

    start(&s, "fk_jacobian", GOLDEN_FK_N, TOL);
    scales(golden_fk_out, GOLDEN_FK_N, GOLDEN_FK_OUT, scale);
    for (int k = 0; k < GOLDEN_FK_N; ++k) {
        tic(&s), golden_fk(&golden_fk_in[7 * k], y), toc(&s);
        compare(&s, y, &golden_fk_out[GOLDEN_FK_OUT * k], GOLDEN_FK_OUT, scale);
    }
    ok &= report(&s, ipt);

    start(&s, "gmr_init", 1, TOL);
    tic(&s), s.rc = vi_gmr_init(&gmr, &golden_gmr_params, NULL), toc(&s);
    ok &= report(&s, ipt);
    start(&s, "gmr_cds", GOLDEN_UNIT_N, TOL);
    scales(golden_gmr_out, GOLDEN_UNIT_N, GOLDEN_GMR_OUT, scale);
    for (int k = 0; k < GOLDEN_UNIT_N; ++k) {
        tic(&s), golden_gmr(&gmr, &golden_gmr_in[3 * k], y), toc(&s);
        compare(&s, y, &golden_gmr_out[GOLDEN_GMR_OUT * k], GOLDEN_GMR_OUT, scale);
    }
    ok &= report(&s, ipt);

    start(&s, "lqr_table_init", 1, TOL);
    tic(&s), s.rc = golden_lqr_table(&lqr), toc(&s);
    scales(golden_lqr_table_out, 2 * GOLDEN_LQR_POINTS, 1, scale);
    for (int i = 0; i < GOLDEN_LQR_POINTS; ++i) {
        compare(&s, &lqr.log_k[i], &golden_lqr_table_out[i], 1, scale);
        compare(&s, &lqr.log_d[i], &golden_lqr_table_out[GOLDEN_LQR_POINTS + i], 1, scale);
    }
    ok &= report(&s, ipt);
    start(&s, "lqr_gains", GOLDEN_UNIT_N, TOL);
    scales(golden_lqr_out, GOLDEN_UNIT_N, GOLDEN_LQR_OUT, scale);
    for (int k = 0; k < GOLDEN_UNIT_N; ++k) {
        tic(&s), golden_lqr(&lqr, &golden_lqr_in[9 * k], y), toc(&s);
        compare(&s, y, &golden_lqr_out[GOLDEN_LQR_OUT * k], GOLDEN_LQR_OUT, scale);
    }
    ok &= report(&s, ipt);

    start(&s, "impedance_step", GOLDEN_UNIT_N, TOL);
    scales(golden_imp_out, GOLDEN_UNIT_N, GOLDEN_IMP_OUT, scale);
    for (int k = 0; k < GOLDEN_UNIT_N; ++k) {
        tic(&s), golden_impedance(&golden_impedance_params, &golden_imp_in[GOLDEN_IMP_IN * k], y), toc(&s);
        compare(&s, y, &golden_imp_out[GOLDEN_IMP_OUT * k], GOLDEN_IMP_OUT, scale);
    }
    ok &= report(&s, ipt);

    start(&s, "door_step", GOLDEN_DOOR_STEPS, TOL);
    double q0[7], dq0[7];
    golden_joint_state(golden_door_in[0], q0, dq0);
    const char *why = "";
    s.rc = vi_door_mode_init(&door, &golden_door_config, &gmr, &lqr, q0, &why);
    scales(golden_door_out, GOLDEN_DOOR_STEPS, GOLDEN_DOOR_OUT, scale);
    for (int k = 0; k < GOLDEN_DOOR_STEPS && s.rc == VI_OK; ++k) {
        tic(&s), golden_door_step(&door, golden_door_in[k], y), toc(&s);
        compare(&s, y, &golden_door_out[GOLDEN_DOOR_OUT * k], GOLDEN_DOOR_OUT, scale);
    }
    ok &= report(&s, ipt);

    static const char *const names[3] = {"guided_velocity_step", "guided_adaptive_step", "guided_ilc_step"};
    const vi_ilc_storage mem = {ilc_profile, GOLDEN_ILC_SAMPLES, ilc_ring, GOLDEN_ILC_HOLD};
    golden_joint_state(golden_guided_in[0], q0, dq0);
    for (int l = 0; l < 3; ++l) {
        start(&s, names[l], GOLDEN_GUIDED_STEPS, TOL_INTEGRATING);
        s.rc = vi_guided_init_in(&guided, &golden_guided_params[l], q0, &mem);
        const double *want = &golden_guided_out[(size_t)l * GOLDEN_GUIDED_STEPS * GOLDEN_GUIDED_OUT];
        scales(want, GOLDEN_GUIDED_STEPS, GOLDEN_GUIDED_OUT, scale);
        for (int k = 0; k < GOLDEN_GUIDED_STEPS && s.rc == VI_OK; ++k) {
            tic(&s), golden_guided_step(&guided, &golden_guided_params[l], golden_guided_in[k], y), toc(&s);
            compare(&s, y, &want[GOLDEN_GUIDED_OUT * k], GOLDEN_GUIDED_OUT, scale);
        }
        ok &= report(&s, ipt);
    }
    /* each law alone (after the door set: the tank's parameters are the door mode's) */
    static vi_tank_state tank;
    static vi_output_chain_state chain;
    static vi_output_chain_params chain_p;
    static vi_guided_gains gains;
    static vi_ilc_state ilc;
    vi_tank_init(&tank, &door.door_p.tank, golden_door_config.tank_T0_J);
    vi_output_chain_panda(&chain_p, 1e-3);
    vi_output_chain_init(&chain);
    vi_adaptive_init(&gains, NULL);
    const int ilc_rc = vi_ilc_init_in(&ilc, &golden_guided_params[2].ilc, &mem);
    static const char *const laws[5] = {"tank_step", "output_chain_step", "velocity_law", "adaptive_law_step",
                                        "ilc_law_step"};
    static const int width[5] = {GOLDEN_TANK_OUT, GOLDEN_CHAIN_OUT, GOLDEN_VEL_OUT, GOLDEN_LEARN_OUT, GOLDEN_LEARN_OUT};
    const double *const want_of[5] = {golden_tank_out, golden_chain_out, golden_vel_out, golden_adaptive_out,
                                      golden_ilc_out};
    for (int l = 0; l < 5; ++l) {
        start(&s, laws[l], GOLDEN_LAW_STEPS, TOL);
        s.rc = l == 4 ? ilc_rc : VI_OK;
        scales(want_of[l], GOLDEN_LAW_STEPS, width[l], scale);
        for (int k = 0; k < GOLDEN_LAW_STEPS; ++k) {
            tic(&s);
            switch (l) {
            case 0: golden_tank(&tank, &door.door_p.tank, &golden_tank_in[GOLDEN_TANK_IN * k], y); break;
            case 1: golden_chain(&chain, &chain_p, &golden_chain_in[GOLDEN_CHAIN_IN * k], y); break;
            case 2: golden_velocity(&golden_guided_params[0].velocity, &golden_vel_in[GOLDEN_VEL_IN * k], y); break;
            case 3:
                golden_adaptive(&gains, &golden_guided_params[1].adaptive, &golden_learn_in[GOLDEN_LEARN_IN * k], y);
                break;
            default: golden_ilc(&ilc, &golden_guided_params[2].ilc, &golden_learn_in[GOLDEN_LEARN_IN * k], y); break;
            }
            toc(&s);
            compare(&s, y, &want_of[l][width[l] * k], width[l], scale);
        }
        ok &= report(&s, ipt);
    }

    /* AES-CMAC (protocol/cmac.h), what an authenticated frame would cost: its key setup once (S-box, round keys,
     * subkeys), then RFC 4493's example 4, 64 bytes (4 blocks; a frame's ID, payload and freshness of 74 bytes
     * would be 5), bit for bit against the RFC's MAC */
    {
        static vi_cmac cmac;
        static const uint8_t key[16] = {0x2b, 0x7e, 0x15, 0x16, 0x28, 0xae, 0xd2, 0xa6,
                                        0xab, 0xf7, 0x15, 0x88, 0x09, 0xcf, 0x4f, 0x3c};
        static const uint8_t want[16] = {0x51, 0xf0, 0xbe, 0xbf, 0x7e, 0x3b, 0x9d, 0x92,
                                         0xfc, 0x49, 0x74, 0x17, 0x79, 0x36, 0x3c, 0xfe};
        static const uint8_t msg[64] = {0x6b, 0xc1, 0xbe, 0xe2, 0x2e, 0x40, 0x9f, 0x96, 0xe9, 0x3d, 0x7e, 0x11, 0x73,
                                        0x93, 0x17, 0x2a, 0xae, 0x2d, 0x8a, 0x57, 0x1e, 0x03, 0xac, 0x9c, 0x9e, 0xb7,
                                        0x6f, 0xac, 0x45, 0xaf, 0x8e, 0x51, 0x30, 0xc8, 0x1c, 0x46, 0xa3, 0x5c, 0xe4,
                                        0x11, 0xe5, 0xfb, 0xc1, 0x19, 0x1a, 0x0a, 0x52, 0xef, 0xf6, 0x9f, 0x24, 0x45,
                                        0xdf, 0x4f, 0x9b, 0x17, 0xad, 0x2b, 0x41, 0x7b, 0xe6, 0x6c, 0x37, 0x10};
        double got[16], expect[16], unit[16];
        for (int i = 0; i < 16; ++i) expect[i] = want[i], unit[i] = 1.0;
        start(&s, "cmac_key_setup", 1, 0.0);
        tic(&s), vi_cmac_init(&cmac, key), toc(&s);
        ok &= report(&s, ipt);
        start(&s, "cmac_64_bytes", 100, 0.0);
        for (int k = 0; k < 100; ++k) {
            uint8_t mac[16];
            tic(&s), vi_cmac_compute(&cmac, msg, sizeof msg, mac), toc(&s);
            for (int i = 0; i < 16; ++i) got[i] = mac[i];
            compare(&s, got, expect, 16, unit);
        }
        ok &= report(&s, ipt);
    }

    /* Authenticated frames (protocol/frame_auth.h), what a step costs the controller: the plant's JointState held, its
     * tag checked (a 74-byte CMAC), and the TorqueCommand's tag made (42 bytes); the plant's frames made here with
     * the same key, every verdict VI_OK */
    {
        static vi_frame_auth plant_auth, ctrl_auth;
        static const uint8_t key[16] = {0x2b, 0x7e, 0x15, 0x16, 0x28, 0xae, 0xd2, 0xa6,
                                        0xab, 0xf7, 0x15, 0x88, 0x09, 0xcf, 0x4f, 0x3c};
        vi_frame_auth_init(&plant_auth, key, VI_AUTH_OWN_SESSION, 0x29292929u);
        vi_frame_auth_init(&ctrl_auth, key, VI_AUTH_ADOPT_SESSION, 0);
        start(&s, "auth_state_and_command", 100, 0.0);
        for (int k = 0; k < 100; ++k) {
            vi_joint_state_msg js = {0};
            js.Step = k;
            js.Q[3] = -2.2;
            vi_torque_command_msg tc = {0};
            tc.StateStep = k;
            tc.Tau[0] = 1.5;
            vi_can_frame js_f, js_tag, tc_f, tc_tag;
            const vi_can_frame *held = 0;
            int index = -1;
            vi_joint_state_pack(&js, (uint8_t)k, &js_f);
            vi_frame_auth_tag(&plant_auth, &js_f, &js_tag);
            vi_torque_command_pack(&tc, (uint8_t)k, &tc_f);
            double verdict[2], expect[2] = {1.0, 1.0}, unit[2] = {1.0, 1.0};
            tic(&s);
            const int held_rc = vi_frame_auth_on_frame(&ctrl_auth, VI_MSG_JOINT_STATE, &js_f);
            const int tag_rc = vi_frame_auth_on_tag(&ctrl_auth, &js_tag, &held, &index);
            const int seal_rc = vi_frame_auth_tag(&ctrl_auth, &tc_f, &tc_tag);
            toc(&s);
            verdict[0] = held_rc == VI_E_PENDING && tag_rc == VI_OK && index == VI_MSG_JOINT_STATE;
            verdict[1] = seal_rc == VI_OK;
            compare(&s, verdict, expect, 2, unit);
        }
        ok &= report(&s, ipt);
    }

    /* the RAM the integrator provides for the state (the core itself holds none) */
    vi_sh_write("{\"state_bytes\": {\"vi_gmr_model\": "), vi_sh_write_u64(sizeof gmr);
    vi_sh_write(", \"vi_lqr_table\": "), vi_sh_write_u64(sizeof lqr), vi_sh_write(", \"vi_door_mode\": "),
        vi_sh_write_u64(sizeof door);
    vi_sh_write(", \"vi_guided_state\": "), vi_sh_write_u64(sizeof guided);
    vi_sh_write(", \"ilc_profile_per_sample\": "), vi_sh_write_u64(sizeof ilc_profile[0]);
    vi_sh_write(", \"ilc_ring_per_step\": "), vi_sh_write_u64(sizeof ilc_ring[0]), vi_sh_write("}}\n");
    vi_sh_write(ok ? "{\"pass\": true}\n" : "{\"pass\": false}\n");
    return ok ? 0 : 1;
}
