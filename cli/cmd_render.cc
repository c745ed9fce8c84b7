// Placeholder until the render subcommand lands (being written in this session).
#include "cli/commands.h"
#include "render/error.h"

namespace transteleop {
int run_render_command(int, char**) { throw Error("the 'render' subcommand is not built yet"); }
}  // namespace transteleop
