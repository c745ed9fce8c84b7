// Placeholder until the demo subcommand lands (being written in this session).
#include "cli/commands.h"
#include "render/error.h"

namespace transteleop {
int run_demo_command(int, char**) { throw Error("the 'demo' subcommand is not built yet"); }
}  // namespace transteleop
