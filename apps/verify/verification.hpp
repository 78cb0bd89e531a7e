// `mesogran verify`: analytic and consistency cases of the DEM engine, each run at several
// resolutions (time-step fractions, stiffness or size ratios) and tabulated with run time.
#pragma once

#include <string>
#include <vector>

namespace mesogran::app {

struct VerifyRow {
  std::string case_id;    // "a".."h"
  std::string quantity;   // what is compared
  std::string resolution; // e.g. "dt=0.1 dt_cr"
  double measured = 0, exact = 0, rel_error = 0, seconds = 0;
};

struct VerifyResult {
  std::vector<VerifyRow> rows;
  bool passed = true;
  std::string verdict; // why it passed or failed, with the tolerance
};

// Case ids in order, with a one-line description each.
std::vector<std::pair<std::string, std::string>> verification_cases();
// Runs one case; throws InputError for an unknown id.
VerifyResult run_verification(const std::string& id);

} // namespace mesogran::app
