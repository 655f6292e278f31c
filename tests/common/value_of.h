#pragma once
// ValueOf: the value of a StatusOr in a test helper that returns one. An error fails the test with its status
// and ends it by an exception (GoogleTest catches it), instead of dereferencing the error and crashing
// the whole test binary.

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include "absl/status/statusor.h"

namespace tandem {

template <typename T>
T ValueOf(absl::StatusOr<T> result, std::string_view what) {
  if (!result.ok()) {
    ADD_FAILURE() << what << ": " << result.status();
    throw std::runtime_error(std::string(what) + " failed");
  }
  return *std::move(result);
}

}  // namespace tandem
