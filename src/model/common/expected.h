#pragma once
// The expected-outcome tier of DESIGN.md section 6: a value, or why there is none, for an
// outcome its caller expects and reads (a slot the campaign's logs do not cover, a map grid
// too fine for the data, a log that cannot be replayed), never an exception it has to catch.
// The reason is an InputError held as a value, so the user's boundary (a command, the Python
// module) throws it as it is with OrThrow: the message, its file and line, exit 2.
// Fits carry their own status (FitResult::termination), as Ceres' Solver::Summary does.

#include <optional>
#include <utility>

#include "model/common/demand.h"
#include "model/common/error.h"

namespace mvemcal {

template <class T>
class Expected {
 public:
  Expected(T value) : value_(std::move(value)) {}     // NOLINT: implicit, as std::optional
  Expected(InputError why) : why_(std::move(why)) {}  // NOLINT

  bool ok() const { return value_.has_value(); }

  const T& value() const& {
    MVEMCAL_DEMAND(ok());
    return *value_;
  }
  T& value() & {
    MVEMCAL_DEMAND(ok());
    return *value_;
  }
  T&& value() && {
    MVEMCAL_DEMAND(ok());
    return std::move(*value_);
  }
  const T* operator->() const { return &value(); }
  const T& operator*() const& { return value(); }

  // Why there is no value (only when !ok()).
  const InputError& why() const {
    MVEMCAL_DEMAND(!ok());
    return *why_;
  }

  // At the user's boundary: the value, or its reason thrown.
  T OrThrow() && {
    if (!ok()) throw *why_;
    return std::move(*value_);
  }
  const T& OrThrow() const& {
    if (!ok()) throw *why_;
    return *value_;
  }

 private:
  std::optional<T> value_;
  std::optional<InputError> why_;
};

}  // namespace mvemcal
