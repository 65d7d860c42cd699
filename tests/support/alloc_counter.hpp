/// @file
/// Counts heap allocations in a test binary: link alloc_counter.cpp (it replaces the global
/// operator new/delete) and wrap the code under test in allocations_during().
#pragma once

#include <functional>

namespace coop::testing {

/// Number of operator new calls made while `body` ran (on any thread).
long allocations_during(const std::function<void()>& body);

}  // namespace coop::testing
