// Every demlab command's declaration: its synopsis, what it does and the options it accepts. The
// top-level `demlab --help` lists the commands from it, `demlab CMD --help` prints one, and CLI11
// parses each command's line against it (util/args.hpp).
#pragma once

#include <string>
#include <vector>

#include "util/args.hpp"

namespace demlab::cli {

// in the order `demlab --help` lists them; each name is "demlab CMD"
const std::vector<CommandSpec>& command_specs();
// the spec of `name` ("run", "gap selftest": what follows `demlab`), or nullptr
const CommandSpec* find_command(const std::string& name);

}  // namespace demlab::cli
