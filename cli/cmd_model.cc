// Placeholder until the model subcommand lands (being written in this session).
#include "cli/commands.h"
#include "render/error.h"

namespace transteleop {
int run_model_command(int, char**) { throw Error("the 'model' subcommand is not built yet"); }
}  // namespace transteleop
