// counting_new.hpp — a test executable's counting global operator new, so a test can assert that
// a real-time call allocates nothing (STYLE habit 4). Link counting_new.cpp into the executable.
//
// Every replaceable form (plain, array, nothrow, aligned) is replaced and all of them end in
// malloc/free: replacing only some lets library code (e.g. std::stable_sort's nothrow temporary
// buffer) pair the runtime's new with our delete, which ASan rightly reports as a mismatch.
#pragma once

#include <cstddef>

namespace counting_new {
void arm(bool on) noexcept;  // arming resets the count; only armed allocations are counted
// Counts only the calling thread's allocations (a daemon's processing thread among others);
// arming resets the count too.
void arm_this_thread(bool on) noexcept;
[[nodiscard]] std::size_t count() noexcept;
}  // namespace counting_new
