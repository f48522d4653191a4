// Error scheme of the bundle library (documented in docs/adjustment.md):
//  - invalid input (a bad value, an unknown or duplicate name, a non-positive sigma, a covariance
//    that is not positive definite) is rejected where it enters, by Problem's add_* functions and
//    the forward intersection's argument checks, with an InputError carrying one line that names
//    the image / point and the field;
//  - everything that depends on the data as a whole (rank defects, a failed factorisation, no
//    convergence) is not an exception: solve() returns a Solution whose termination and
//    diagnostics say what happened, by name. Results never hold NaN.
#pragma once

#include <stdexcept>

namespace georef::host::bundle {

/// A value handed to the bundle library is invalid; what() is one line naming it.
class InputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

}  // namespace georef::host::bundle
