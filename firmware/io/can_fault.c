#define _POSIX_C_SOURCE 200809L
#include "io/can_fault.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/vi_error.h"

int vi_can_fault_parse(const char *options, vi_can_fault_params *p, char *why, int size)
{
    *p = (vi_can_fault_params){.busoff_ms = 128.0 * 11.0 * 1e-3, .seed = 1};
    char buf[256];
    if (snprintf(buf, sizeof buf, "%s", options) >= (int)sizeof buf) {
        snprintf(why, (size_t)size, "faulty: options longer than %zu characters", sizeof buf - 1);
        return VI_E_ARG;
    }
    for (char *save = NULL, *opt = strtok_r(buf, ",", &save); opt; opt = strtok_r(NULL, ",", &save)) {
        char *eq = strchr(opt, '=');
        char *end = NULL;
        const double v = eq ? strtod(eq + 1, &end) : (double)NAN;
        if (eq) *eq = '\0';
        const int number = eq && end != eq + 1 && *end == '\0' && isfinite(v);
        struct {
            const char *name;
            double *field, lo, hi;
        } const reals[] = {{"drop", &p->drop, 0, 1},
                           {"burst", &p->burst, 0, 1e6},
                           {"corrupt", &p->corrupt, 0, 1},
                           {"reorder", &p->reorder, 0, 1},
                           {"delay_ms", &p->delay_ms, 0, 1e4},
                           {"jitter_ms", &p->jitter_ms, 0, 1e4},
                           {"busoff_ms", &p->busoff_ms, 0, 1e6}};
        int known = 0;
        for (size_t i = 0; i < sizeof reals / sizeof reals[0] && !known; ++i) {
            if (strcmp(opt, reals[i].name) != 0) continue;
            known = 1;
            if (!number || v < reals[i].lo || v > reals[i].hi) {
                snprintf(why, (size_t)size, "faulty: %s must be a number in [%g, %g], got '%s'", opt, reals[i].lo,
                         reals[i].hi, eq ? eq + 1 : "");
                return VI_E_ARG;
            }
            *reals[i].field = v;
        }
        if (known) continue;
        if (strcmp(opt, "seed") == 0 && number && v >= 0 && v == floor(v) && v < 9e15) {
            p->seed = (uint64_t)v;
        } else if (strcmp(opt, "clock") == 0 && eq && (!strcmp(eq + 1, "wall") || !strcmp(eq + 1, "steps"))) {
            p->clock_steps = strcmp(eq + 1, "steps") == 0;
        } else {
            snprintf(why, (size_t)size,
                     "faulty: '%s' is no option (drop, burst, corrupt, busoff_ms, reorder, delay_ms, jitter_ms, seed, "
                     "clock=wall|steps), or its value is wrong",
                     opt);
            return VI_E_ARG;
        }
    }
    return VI_OK;
}

void vi_can_fault_init(vi_can_fault *m, const vi_can_fault_params *p)
{
    memset(m, 0, sizeof *m);
    m->p = *p;
    m->busoff_until_ms = -INFINITY;
}

/* the slot of an ID, *fresh when it is new: its stream seeded by the seed and the ID (never 0) */
static vi_can_fault_id *slot(vi_can_fault *m, uint32_t id, int *fresh)
{
    *fresh = 0;
    for (int i = 0; i < m->ids; ++i)
        if (m->id[i].id == id) return &m->id[i];
    *fresh = 1;
    vi_can_fault_id *s = &m->id[m->ids < VI_CAN_FAULT_IDS ? m->ids++ : VI_CAN_FAULT_IDS - 1];
    *s = (vi_can_fault_id){.id = id, .rng = (m->p.seed * 0x9E3779B97F4A7C15ULL) ^ (id * 0xBF58476D1CE4E5B9ULL) ^ 1u};
    return s;
}

/* xorshift64*: one draw per decision, in a fixed order per frame */
static double uniform(vi_can_fault_id *s)
{
    s->rng ^= s->rng >> 12;
    s->rng ^= s->rng << 25;
    s->rng ^= s->rng >> 27;
    return (double)((s->rng * 0x2545F4914F6CDD1DULL) >> 11) * (1.0 / 9007199254740992.0);
}

/* Gilbert-Elliott with a stationary loss of p.drop and bursts of mean length p.burst; Bernoulli without bursts */
static int lost(const vi_can_fault *m, vi_can_fault_id *s)
{
    const double u = uniform(s);
    if (m->p.burst <= 1.0 || m->p.drop <= 0.0 || m->p.drop >= 1.0) return u < m->p.drop;
    const double exit = 1.0 / m->p.burst, enter = m->p.drop * exit / (1.0 - m->p.drop);
    s->bad = s->bad ? !(u < exit) : u < enter;
    return s->bad;
}

/* the retransmissions of one frame: 1 when it got through, 0 when the node went bus-off with it */
static int transmitted(vi_can_fault *m, vi_can_fault_id *s, double now_ms)
{
    while (m->p.corrupt > 0.0 && uniform(s) < m->p.corrupt) {
        m->stats.errors++;
        m->tec += 8;
        if (m->tec > m->stats.tec_max) m->stats.tec_max = m->tec;
        if (m->tec >= VI_CAN_TEC_BUSOFF) {
            m->stats.busoff++;
            m->busoff_until_ms = now_ms + m->p.busoff_ms;
            return 0;
        }
    }
    if (m->tec > 0) m->tec--;
    return 1;
}

/* 1 when f repeats the last frame of its ID from byte 3 on (FNV-1a of its length and those bytes); remembers it */
static int repeats(vi_can_fault_id *s, const vi_can_frame *f, int fresh)
{
    uint64_t h = 1469598103934665603ULL ^ f->len;
    for (int i = 3; i < f->len; ++i) h = (h ^ f->data[i]) * 1099511628211ULL;
    const int same = !fresh && s->last_hash == h;
    s->last_hash = h;
    return same;
}

static void put(vi_can_frame *out, int out_max, int *n, const vi_can_frame *f)
{
    if (*n < out_max) out[(*n)++] = *f;
}

void vi_can_fault_apply(vi_can_fault *m, double now_ms, const vi_can_frame *in, int n, vi_can_frame *out, int out_max,
                        int *n_out)
{
    if (m->p.clock_steps) now_ms = (m->now_ms += 1.0);
    *n_out = 0;
    for (int i = 0; i < n; ++i) {
        const vi_can_frame *f = &in[i];
        int fresh;
        vi_can_fault_id *s = slot(m, f->id, &fresh);
        if (repeats(s, f, fresh)) {
            m->stats.repeats++;
            put(out, out_max, n_out, f);
            continue;
        }
        if (now_ms < m->busoff_until_ms) {
            m->stats.busoff_dropped++;
            continue;
        }
        if (m->tec >= VI_CAN_TEC_BUSOFF) m->tec = 0; /* recovered: 128 x 11 recessive bits seen */
        if (lost(m, s)) {
            m->stats.dropped++;
            continue;
        }
        if (!transmitted(m, s, now_ms)) {
            m->stats.busoff_dropped++;
            continue;
        }
        const double hold_ms = m->p.delay_ms + m->p.jitter_ms * (2.0 * uniform(s) - 1.0);
        if ((m->p.delay_ms > 0.0 || m->p.jitter_ms > 0.0) && m->held < VI_CAN_FAULT_HELD) {
            m->held_f[m->held] = *f;
            m->held_due_ms[m->held++] = now_ms + (hold_ms > 0.0 ? hold_ms : 0.0);
            m->stats.delayed++;
            continue;
        }
        if (m->has_reorder) { /* the frame held back goes after this one */
            put(out, out_max, n_out, f);
            put(out, out_max, n_out, &m->reorder);
            m->has_reorder = 0;
        } else if (m->p.reorder > 0.0 && uniform(s) < m->p.reorder) {
            m->reorder = *f;
            m->has_reorder = 1;
            m->stats.reordered++;
        } else {
            put(out, out_max, n_out, f);
        }
    }
}

void vi_can_fault_due(vi_can_fault *m, double now_ms, vi_can_frame *out, int out_max, int *n_out)
{
    if (m->p.clock_steps) now_ms = m->now_ms; /* the model's own clock, as the frames were held by it */
    *n_out = 0;
    int kept = 0;
    for (int i = 0; i < m->held; ++i) {
        if (m->held_due_ms[i] <= now_ms && *n_out < out_max) {
            out[(*n_out)++] = m->held_f[i];
        } else {
            m->held_f[kept] = m->held_f[i];
            m->held_due_ms[kept++] = m->held_due_ms[i];
        }
    }
    m->held = kept;
}
