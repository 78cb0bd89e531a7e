// Reorganisation of the meso-structure between two states (thesis §2.3.2): identities of loops
// (GrainLoop::key: grain set and wall sides) and rattlers, loss and gain (2.32, 2.33) and surviving
// rate (2.34) per category.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "analysis/loops.hpp"

namespace mesogran::analysis {

// Categories of meso-structures: loop orders and rattlers.
enum MesoKind { kL3 = 0, kL4 = 1, kL5 = 2, kL6plus = 3, kRattler = 4, kMesoKinds = 5 };

// The identities present in one state, per category, sorted.
struct MesoSet {
  std::array<std::vector<std::uint64_t>, kMesoKinds> keys;
};
MesoSet meso_set(const LoopSet& loops);

struct RelativeEvolution {
  std::array<double, kMesoKinds> loss{}, gain{}; // fractions of the reference counts
};
// Loss (2.32) and gain (2.33) from state a to state b, over the counts of ref.
RelativeEvolution relative_evolution(const MesoSet& a, const MesoSet& b, const MesoSet& ref);

// Fraction of the structures of ref still present in now, per category. (2.34) as printed
// reads |S_ref - S_ref n S(t)| / |S_ref|, the part that vanished; the text defines the rate as
// the part "still existing", which is what is returned: |S_ref n S(t)| / |S_ref|.
std::array<double, kMesoKinds> surviving_rate(const MesoSet& ref, const MesoSet& now);

} // namespace mesogran::analysis
