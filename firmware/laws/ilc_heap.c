/* The ILC's storage from the heap, for hosts (varimp_ctrl, the tests). Kept out of the microcontroller
 * build, whose link refuses malloc: there the integrator passes static arrays to vi_ilc_init_in. */
#include <stdlib.h>

#include "common/vi_error.h"
#include "laws/guided_laws.h"

int vi_ilc_init(vi_ilc_state *s, const vi_ilc_params *p)
{
    const size_t samples = vi_ilc_samples(p);
    if (!samples) {
        *s = (vi_ilc_state){0};
        return VI_E_ARG;
    }
    vi_ilc_storage mem = {calloc(samples, sizeof *mem.profile), samples,
                          p->hold_steps ? calloc(p->hold_steps, sizeof *mem.ring) : NULL, p->hold_steps};
    if (!mem.profile || (p->hold_steps && !mem.ring)) {
        free(mem.profile);
        free(mem.ring);
        *s = (vi_ilc_state){0};
        return VI_E_SYS;
    }
    return vi_ilc_init_in(s, p, &mem);
}

void vi_ilc_free(vi_ilc_state *s)
{
    free(s->profile);
    free(s->ring);
    *s = (vi_ilc_state){0};
}
