// SPDX-License-Identifier: MIT
// The contact law's sub-model slots: descriptions.
#include "core/contact_models.h"

namespace cratersim {

std::string describe(const ContactModel& m)
{
    return to_string(m.normal) + ", " + to_string(m.damping) + " damping, tangential " + to_string(m.tangential) +
           ", rolling " + to_string(m.rolling);
}

}  // namespace cratersim
