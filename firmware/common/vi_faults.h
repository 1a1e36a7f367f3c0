/* The controller's two bit fields. Their names and values are declared once, as the DBC's value tables
 * (CtrlStatus.Faults and CtrlStatus.Status in firmware/protocol/varimp.dbc), and generated into
 * protocol/varimp_codes.h by the build (tools/varimp_tools/dbc_codes.py):
 *  - faults (vi_fault), latched: set once, the command ramps to the safe torque and stays there until a
 *    restart; telemetry fault_bits, CtrlStatus.Faults;
 *      NONFINITE_COMMAND   a torque command held NaN or Inf
 *      LAW_INPUT           a control law refused its input (NaN, out of range)
 *      STATE_STALE         joint state frames stopped arriving
 *      STATE_INVALID       max_invalid_states joint-state frames in a row failed length, CRC or counter checks
 *      (bits 4 and 5 held WRENCH_BOUND and TANK_DEPLETED before they became status bits: left unused)
 *      DEADLINE            the 1 kHz deadline was missed too often
 *      PLANT_BRAKED        the plant reported its brake engaged (its watchdog or an E-stop)
 *      STATE_IMPLAUSIBLE   a CRC-valid joint state the arm cannot be in (beyond a stop, twice its rated speed,
 *                          a clipped value): latched at once
 *  - status (vi_status), per step: true of this step only, the arm stays under control; telemetry
 *    status_bits, CtrlStatus.Status (the latest step's);
 *      WRENCH_BOUND        the human wrench exceeded its bound: not followed this step
 *      TANK_DEPLETED       the energy tank cut the varying stiffness this step (K = K_c) */
#ifndef VI_FAULTS_H
#define VI_FAULTS_H

#include "protocol/varimp_codes.h"

#endif
