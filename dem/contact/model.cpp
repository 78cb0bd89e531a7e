#include "dem/contact/model.hpp"

#include <cmath>

#include "base/error.hpp"

namespace mesogran::dem {

void ContactModel::validate() const {
  MESOGRAN_REQUIRE(normal.young > 0 && std::isfinite(normal.young),
                   "contact modulus E must be positive");
  MESOGRAN_REQUIRE(tangential.stiffness_ratio >= 0, "stiffness ratio kt/kn must be >= 0");
  MESOGRAN_REQUIRE(damping.ratio >= 0, "normal damping ratio must be >= 0");
  MESOGRAN_REQUIRE(friction >= 0, "friction must be >= 0");
  MESOGRAN_REQUIRE(rolling.coefficient >= 0, "rolling coefficient must be >= 0");
  MESOGRAN_REQUIRE(rolling.stiffness_ratio > 0, "rolling stiffness ratio must be positive");
}

} // namespace mesogran::dem
