// The counts both programs' run summaries carry when they are asked for: what authentication refused
// (--auth-key) and what a faulty: link's fault model did, into the optional fields of either summary struct.
#pragma once

extern "C" {
#include "io/can_fault.h"
#include "protocol/frame_auth.h"
}

namespace varimp {

template <class Summary>
void put_link_counts(Summary &s, const vi_frame_auth_stats *auth, const vi_can_fault_stats *fault)
{
    s.has_auth_refused = s.has_unauth_stops = auth != nullptr;
    if (auth) {
        s.auth_refused = static_cast<long long>(auth->bad_mac + auth->stale);
        s.unauth_stops = static_cast<long long>(auth->unauth_stops);
    }
    s.has_fault_dropped = s.has_fault_errors = s.has_fault_busoff = fault != nullptr;
    s.has_fault_busoff_dropped = s.has_fault_reordered = s.has_fault_delayed = fault != nullptr;
    if (fault) {
        s.fault_dropped = static_cast<long long>(fault->dropped);
        s.fault_errors = static_cast<long long>(fault->errors);
        s.fault_busoff = static_cast<long long>(fault->busoff);
        s.fault_busoff_dropped = static_cast<long long>(fault->busoff_dropped);
        s.fault_reordered = static_cast<long long>(fault->reordered);
        s.fault_delayed = static_cast<long long>(fault->delayed);
    }
}

}  // namespace varimp
