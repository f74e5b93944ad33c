// Command-line plumbing shared by the demlab subcommands.
#pragma once

#include "util/args.hpp"

namespace demlab::cli {

using demlab::Args;

int default_threads();
int cmd_pack(const Args& args);
int cmd_bench(const Args& args);

}  // namespace demlab::cli
