#pragma once
// Umbrella header of the io module: case files (TOML) read into a bem::Problem and solver
// options, their key schema, positions files and the conversion of results to SI.
#include <mrfluid/io/config.hpp>
#include <mrfluid/io/config_error.hpp>
#include <mrfluid/io/positions_file.hpp>
#include <mrfluid/io/schema.hpp>
#include <mrfluid/io/units.hpp>
