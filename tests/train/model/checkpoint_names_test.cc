// The tensor names and shapes every model kind stores in its checkpoints, against the lists in
// tests/train/model/checkpoint_names/: checkpoints written by earlier builds load only while these
// stay the same, so a rename or reshape must fail here (and then map the old names, or bump the
// checkpoint format version with an error that says so). TT_WRITE_CHECKPOINT_NAMES=1 rewrites the
// lists from this build.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "train/model/model.h"
#include "train/model/model_config.h"

namespace transteleop {
namespace {

std::string names_of(ModelKind kind, TransteleopVariant variant) {
  ModelConfig config = default_model_config(kind);
  config.net.variant = variant;
  const auto model = make_model(config);
  std::ostringstream os;
  for (const ParamRef& p : model->params()) os << "param " << p.name << ' ' << p.value->shape() << '\n';
  for (const ParamRef& b : model->buffers()) os << "buffer " << b.name << ' ' << b.value->shape() << '\n';
  return os.str();
}

void check_against_list(const std::string& list, const std::string& names) {
  const std::string path = std::string(TT_SOURCE_DIR) + "/tests/train/model/checkpoint_names/" + list;
  const char* write = std::getenv("TT_WRITE_CHECKPOINT_NAMES");
  if (write != nullptr && std::string(write) == "1") {
    std::ofstream(path) << names;
    return;
  }
  std::ifstream in(path);
  ASSERT_TRUE(in) << "missing " << path << " (TT_WRITE_CHECKPOINT_NAMES=1 writes it)";
  std::stringstream want;
  want << in.rdbuf();
  EXPECT_EQ(names, want.str()) << "the checkpoint tensor names or shapes of " << list
                               << " changed: older checkpoints would no longer load";
}

TEST(CheckpointNames, EveryModelKindKeepsItsTensorNames) {
  check_against_list("transteleop_compact.txt", names_of(ModelKind::kTransteleop, TransteleopVariant::kCompact));
  check_against_list("transteleop_paper.txt", names_of(ModelKind::kTransteleop, TransteleopVariant::kPaper));
  check_against_list("robotonly.txt", names_of(ModelKind::kRobotonly, TransteleopVariant::kCompact));
  check_against_list("teachnet.txt", names_of(ModelKind::kTeachNet, TransteleopVariant::kCompact));
  check_against_list("ganteleop.txt", names_of(ModelKind::kGanteleop, TransteleopVariant::kCompact));
}

}  // namespace
}  // namespace transteleop
