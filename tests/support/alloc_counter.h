#pragma once

#include <cstddef>

namespace palpa::test {

// Number of calls to the global operator new in this process so far (all threads).
std::size_t allocationCount();

}  // namespace palpa::test
