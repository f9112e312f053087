// Counts every heap allocation of the test_estimate executable, so a test can assert that a
// real-time call allocates nothing. malloc itself is counted (not only operator new): Eigen
// allocates with std::malloc, and libstdc++'s operator new ends in malloc too. Under a sanitizer
// (which owns malloc) counting is unavailable and counting() is false.
#pragma once

namespace est_test {
long allocations() noexcept;
bool counting() noexcept;
}  // namespace est_test
