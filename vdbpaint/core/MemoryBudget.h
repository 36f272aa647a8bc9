#pragma once
/// @file MemoryBudget.h
/// @brief How much a command may allocate, and refusing work up front that would exceed it.
///
/// Commands estimate what they will allocate (voxels, stencils, images) before doing any work and
/// call requireMemory(), so a resource bomb ends at once in a clear error naming the option to
/// change, instead of in std::bad_alloc after seconds of allocation.

#include <cstdint>
#include <string>

namespace vdbpaint {

/// Sets the budget (bytes) that memoryBudgetBytes() reports; 0 restores "what the system can give".
void setMemoryBudget(uint64_t bytes);

/// The budget in bytes: the one set by setMemoryBudget() (the CLI's --max-memory), else the
/// smaller of the memory available (MemAvailable) and the address space left under ulimit -v.
uint64_t memoryBudgetBytes();

/// Parses a size such as "512M", "2G", "1.5GiB" or "1000000" (bytes; K, M, G, T are powers of 1024).
/// @throw InputError naming @a what when the text is not a positive size.
uint64_t parseByteSize(const std::string& text, const std::string& what);

/// "1.5 GiB", "320 MiB", "12 KiB".
std::string formatBytes(double bytes);

/// @throw InputError "<what> would need about X, more than the Y available (--max-memory or the
/// system's); <advice>" when @a bytes exceeds memoryBudgetBytes().
void requireMemory(double bytes, const std::string& what, const std::string& advice);

} // namespace vdbpaint
