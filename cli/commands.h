// The subcommands of the `transteleop` binary. Each takes the arguments after its own name
// (argv[0] is the first argument, not the program) and returns the process exit code.
#pragma once

namespace transteleop {

int run_model_command(int argc, char** argv);   // transteleop model info ...   (cmd_model.cc)
int run_render_command(int argc, char** argv);  // transteleop render ...       (cmd_render.cc)
int run_dataset_command(int argc, char** argv); // transteleop dataset ...      (cmd_dataset.cc)
int run_train_command(int argc, char** argv);   // transteleop train ...        (cmd_train.cc)
int run_evaluate_command(int argc, char** argv); // transteleop evaluate ...   (cmd_evaluate.cc)
int run_ablate_command(int argc, char** argv);   // transteleop ablate ...     (cmd_ablate.cc)
int run_export_command(int argc, char** argv);   // transteleop export ...     (cmd_export.cc)
int run_infer_command(int argc, char** argv);    // transteleop infer ...      (cmd_infer.cc)
int run_hand_command(int argc, char** argv);     // transteleop hand ...       (cmd_hand.cc)

}  // namespace transteleop
