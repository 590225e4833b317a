// SPDX-License-Identifier: MIT
// The stored precision of a grain-grain contact's history (NeighborLists::pair_history).
#pragma once

namespace cratersim::sim {

/// A grain-grain contact's history value as stored between steps: single precision, widened to
/// double for the contact law and rounded back once per step (sim/README.md, "Contact history in
/// floats": the history was the largest stream of the force pass on a bed at rest). The large
/// particles' and the walls' contacts, few, keep doubles.
using PairHistory = float;

}  // namespace cratersim::sim
