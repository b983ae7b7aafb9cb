#pragma once
// Umbrella header of the fmm module: quadtree, interaction lists, expansions, near-field
// kernels and the choice of parameters. The module knows nothing of particles or time;
// the task graph that schedules these kernels lives in engine/.
#include <mrfluid/fmm/expansions.hpp>
#include <mrfluid/fmm/interaction_lists.hpp>
#include <mrfluid/fmm/p2p.hpp>
#include <mrfluid/fmm/parameters.hpp>
#include <mrfluid/fmm/tree.hpp>
#include <mrfluid/fmm/types.hpp>
