// Per-contact state that lives from step to step, stored beside the neighbour list (PairList)
// and each wall's candidate list (Wall): one array per slot, one value per listed contact.
// A sub-model that needs a new slot adds it here; the neighbour rebuild, the grain reordering
// and the checkpoint carry every slot through each_slot.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

namespace mesogran::dem {

struct ContactHistory {
  std::vector<double> ut;   // tangential displacement along t = ez x n, m (2.15); 0: none
  std::vector<double> slip; // slip dissipation (3.17) since the last reset_slip, J
  std::vector<double> roll; // elastic relative rolling rotation theta_r, rad (rolling.hpp)

  static constexpr std::size_t kSlots = 3;
  using Values = std::array<double, kSlots>;
  // f(name, slot) for every slot: the checkpoint stores each under its name.
  template <class H, class F> static void each_slot(H& h, F&& f) {
    f("ut", h.ut);
    f("slip", h.slip);
    f("roll", h.roll);
  }
  // Sizes every slot to n contacts without history.
  void assign_history(std::size_t n) {
    each_slot(*this, [n](const char*, std::vector<double>& v) { v.assign(n, 0.0); });
  }
  void clear_history() {
    each_slot(*this, [](const char*, std::vector<double>& v) { v.clear(); });
  }
  Values history(std::size_t k) const {
    Values out{};
    std::size_t s = 0;
    each_slot(*this, [&](const char*, const std::vector<double>& v) { out[s++] = v[k]; });
    return out;
  }
  void set_history(std::size_t k, const Values& h) {
    std::size_t s = 0;
    each_slot(*this, [&](const char*, std::vector<double>& v) { v[k] = h[s++]; });
  }
  void push_history(const Values& h) {
    std::size_t s = 0;
    each_slot(*this, [&](const char*, std::vector<double>& v) { v.push_back(h[s++]); });
  }
  // True when contact k carries some state worth keeping over a rebuild.
  static bool any(const Values& h) {
    for (double v : h)
      if (v != 0.0) return true;
    return false;
  }
};

} // namespace mesogran::dem
