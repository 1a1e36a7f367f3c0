/* The guided step with the ILC's storage from the heap, for hosts (varimp_ctrl, the tests); the
 * microcontroller build leaves this file out and passes static storage to vi_guided_init_in. */
#include "core/guided_step.h"
#include "common/vi_error.h"

#include <stdlib.h>

int vi_guided_init(vi_guided_state *s, const vi_guided_params *p, const double q_rad[7])
{
    if (p->law != VI_LAW_ILC) return vi_guided_init_in(s, p, q_rad, NULL);
    const size_t samples = vi_ilc_samples(&p->ilc);
    if (!samples) return VI_E_ARG;
    vi_ilc_storage mem = {calloc(samples, sizeof *mem.profile), samples,
                          p->ilc.hold_steps ? calloc(p->ilc.hold_steps, sizeof *mem.ring) : NULL, p->ilc.hold_steps};
    int rc = (!mem.profile || (p->ilc.hold_steps && !mem.ring)) ? VI_E_SYS : vi_guided_init_in(s, p, q_rad, &mem);
    if (rc != VI_OK) {
        free(mem.profile);
        free(mem.ring);
        s->ilc.profile = NULL;
        s->ilc.ring = NULL;
    }
    return rc;
}

void vi_guided_free(vi_guided_state *s)
{
    if (s->ilc.profile) vi_ilc_free(&s->ilc);
}
