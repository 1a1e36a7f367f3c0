#include "joint_friction.hpp"

#include <cmath>

namespace varimp {

void joint_friction(const JointFrictionParams &p, int dof, const double *dq, double *tau)
{
    for (int i = 0; i < dof; ++i) {
        switch (p.model) {
        case FrictionModel::Off: tau[i] = 0.0; break;
        case FrictionModel::Viscous: tau[i] = -p.viscous_Nms_rad[i] * dq[i]; break;
        case FrictionModel::Identified: {  // the model gives the torque the motor spends on friction
            const double phi1 = p.phi1_Nm[i], phi2 = p.phi2_s_rad[i], phi3 = p.phi3_rad_s[i];
            tau[i] = -(phi1 / (1.0 + std::exp(-phi2 * (dq[i] + phi3))) - phi1 / (1.0 + std::exp(-phi2 * phi3)));
            break;
        }
        }
    }
}

}  // namespace varimp
