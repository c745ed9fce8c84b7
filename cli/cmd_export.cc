// transteleop export RUN_OR_CKPT --out model.ttm [--precision fp32|bf16] [--onnx model.onnx]:
// a trained generator's inference path as a frozen model file (runtime/model_export.h,
// docs/model_format.md), and optionally as ONNX.
#include <cstdio>
#include <filesystem>

#include "cli/args.h"
#include "cli/commands.h"
#include "core/crc32.h"
#include "core/error.h"
#include "dataset/dataset_config.h"
#include "dataset/shard_reader.h"
#include "render/render_config.h"
#include "render/shadow_builtin.h"
#include "runtime/model_export.h"
#include "runtime/model_file.h"
#include "runtime/onnx_export.h"
#include "train/loop/checkpoint.h"
#include "train/loop/predict.h"
#include "train/loop/train_config.h"
#include "train/model/model.h"
#include "train/model/release_joint_map.h"

namespace transteleop {

namespace {

namespace fs = std::filesystem;

// The human crop options of the dataset in `dir`: its first complete shard's generator config.
HandCropOptions dataset_crop_options(const std::string& dir) {
  if (!fs::is_directory(dir)) throw Error(str("--data '", dir, "' is not a directory"));
  std::vector<std::string> shards;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().extension() == ".h5") shards.push_back(e.path().string());
  std::sort(shards.begin(), shards.end());
  for (const std::string& s : shards) {
    const std::optional<ShardInfo> info = read_shard_info(s);
    if (!info || !info->complete) continue;
    if (info->origin != "synthetic")
      throw Error(str("--data '", dir, "' holds imported recordings; their crop is the import config's ",
                      "human_crop: give --crop-config with a YAML holding that human_crop section"));
    return parse_dataset_config(info->generator_config, s + " (its generator config)", dir).human_crop;
  }
  throw Error(str("--data '", dir, "' has no complete shard (*.h5) to read the crop options from"));
}

std::string hex8(uint32_t v) {
  char b[9];
  std::snprintf(b, sizeof b, "%08x", v);
  return b;
}

}  // namespace

int run_export_command(int argc, char** argv) {
  ArgParser p("transteleop export",
              "Export a trained Transteleop generator (transteleop or ganteleop runs) as a frozen\n"
              "model file for the runtime (docs/model_format.md): the STN, the encoder, the\n"
              "embedding and the joint module, BatchNorm folded, no dropout, no decoder; the joint\n"
              "names and limits, the crop options and the training config's digest go with it.");
  p.positional("RUN_OR_CKPT", "a run directory (its best.ckpt) or a checkpoint file");
  p.option("out", "MODEL.ttm", "the model file to write");
  p.option("precision", "fp32|bf16", "the stored weights' precision (the engine runs it)", "fp32");
  p.option("onnx", "MODEL.onnx", "also write the same path as ONNX (opset 16)");
  p.option("checkpoint", "NAME", "which checkpoint of a run directory", "best.ckpt");
  p.option("data", "DIR", "the training dataset, whose human_crop options are stored (default: the "
           "crop defaults, which every shipped dataset config uses)");
  p.option("crop-config", "YAML", "a file with a human_crop: section to store instead");
  p.epilog("Example:\n  transteleop export out/demo/run --out out/demo/model.ttm --precision bf16\n");
  if (!p.parse(argc, argv)) return p.exit_code();
  if (!p.has("out")) throw Error("--out MODEL.ttm is required");
  std::string ckpt = p.positional_value("RUN_OR_CKPT");
  if (fs::is_directory(ckpt)) ckpt = (fs::path(ckpt) / p.get("checkpoint")).string();
  if (!fs::exists(ckpt)) throw Error(str("no checkpoint '", ckpt, "'"));
  const std::string precision = p.get("precision");
  if (precision != "fp32" && precision != "bf16")
    throw Error(str("--precision '", precision, "', expected fp32 or bf16"));

  const CheckpointMeta saved = read_checkpoint_meta(ckpt);
  const TrainConfig cfg = parse_train_config(saved.config_text, ckpt + " (its stored config)");
  const ModelKind kind = cfg.model.kind;
  if (kind == ModelKind::kRobotonly)
    throw Error(str("'", ckpt, "' is a robotonly model: it reads robot images, not the operator's hand, so ",
                    "there is nothing to teleoperate with; export a transteleop or ganteleop run"));
  if (kind == ModelKind::kTeachNet)
    throw Error(str("'", ckpt, "' is a teachnet model; export supports the Transteleop generator ",
                    "(transteleop and ganteleop runs)"));
  std::unique_ptr<Model> model = make_model(cfg.model);
  load_checkpoint(ckpt, *model);

  // The generator's tensors by their TransteleopNet names (GANteleop prefixes them with "gen.").
  NamedTensors tensors;
  const std::string prefix = kind == ModelKind::kGanteleop ? "gen." : "";
  auto add = [&](const std::vector<ParamRef>& refs) {
    for (const ParamRef& r : refs)
      if (r.name.rfind(prefix, 0) == 0) tensors[r.name.substr(prefix.size())] = r.value;
  };
  add(model->params());
  add(model->buffers());

  ModelInfo info;
  info.model_kind = model->kind();
  info.joint_names = shadow_release_joint_names();
  const ReleaseJointLimits limits = shadow_release_joint_limits();
  info.lower_rad.assign(limits.lower_rad.data(), limits.lower_rad.data() + limits.lower_rad.size());
  info.upper_rad.assign(limits.upper_rad.data(), limits.upper_rad.data() + limits.upper_rad.size());
  std::string crop_from = "the crop defaults";
  if (p.has("crop-config")) {
    ConfigReader root = ConfigReader::load(p.get("crop-config"));
    info.crop = read_hand_crop_options(root.section("human_crop"));
    crop_from = p.get("crop-config");
  } else if (p.has("data")) {
    info.crop = dataset_crop_options(p.get("data"));
    crop_from = p.get("data");
  }
  info.config_digest = hex8(crc32_update(0, reinterpret_cast<const uint8_t*>(saved.config_text.data()),
                                         saved.config_text.size()));
  info.source = str(fs::absolute(ckpt).string(), " (", checkpoint_digest(ckpt), ")");

  TransteleopConfig net = cfg.model.net;
  net.decoder = false;
  ExportOptions eo;
  eo.precision = precision == "bf16" ? ModelPrecision::kBf16 : ModelPrecision::kFp32;
  const InferenceModel m = fold_transteleop(net, tensors, release_joint_map(cfg.model.joint_output), info, eo);
  const std::string out = p.get("out");
  if (fs::path(out).has_parent_path()) fs::create_directories(fs::path(out).parent_path());
  write_model_file(out, m);
  std::printf("exported %s (%s, %s, %s STN, epoch %lld) -> %s (%s, %.1f MB); crop from %s\n", ckpt.c_str(),
              info.model_kind.c_str(), m.net.variant == TransteleopVariant::kPaper ? "paper" : "compact",
              m.net.use_stn ? "with" : "without", static_cast<long long>(saved.epoch), out.c_str(),
              precision_name(m.precision), double(fs::file_size(out)) / 1e6, crop_from.c_str());
  if (p.has("onnx")) {
    write_onnx(m, p.get("onnx"));
    std::printf("ONNX (opset 16): %s\n", p.get("onnx").c_str());
  }
  return 0;
}

}  // namespace transteleop
