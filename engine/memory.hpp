#pragma once
// Process-wide memory settings for a program that solves many times over (a time stepper:
// every solve builds its mesh, near matrix and FMM plan afresh, megabytes each).
//
// glibc's malloc hands large freed blocks back to the system (munmap, or trimming the
// heap's top) and the next solve's arrays then page-fault their memory in again: 67 600
// page faults in 28 solves of the seed's 30 % case, 4 % of its time (perf/RESULTS.md).
// keep_freed_memory() tells malloc to keep what it has: the process's footprint stays at
// its peak, which a simulation reaches in its first steps anyway. The mrfluid command and
// the benchmarks call it first thing; a program that embeds the engine may do the same.
namespace mrf::engine {

/// Keeps freed memory in the process (glibc: mallopt's trim and mmap thresholds); does
/// nothing elsewhere. Call once, before the first allocation that matters.
void keep_freed_memory();

}  // namespace mrf::engine
