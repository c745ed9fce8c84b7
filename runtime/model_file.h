// The frozen model file (.ttm): an InferenceModel on disk (docs/model_format.md).
//
//   bytes 0..7    magic 0x89 'T' 'T' 'M' '\r' '\n' 0x1a '\n' (catches text-mode and 7-bit damage)
//   bytes 8..11   u32 format version (kModelFormatVersion)
//   bytes 12..15  u32 header length H
//   16 .. 16+H    the header: UTF-8 YAML (the model's metadata and its tensor table)
//   then the tensors, each at the 64-byte aligned offset the table gives (from the file start),
//   little-endian: f32, or bf16 (the upper 16 bits of the fp32 value)
//   last 4 bytes  u32 CRC-32 of every byte before it
// Little-endian throughout. Written to "<path>.partial", fsynced and renamed into place.
#pragma once

#include <cstdint>
#include <string>

#include "runtime/inference_model.h"

namespace transteleop {

inline constexpr uint32_t kModelFormatVersion = 1;

// Throws Error naming the file when it cannot be written (a previous file at `path` is kept).
void write_model_file(const std::string& path, const InferenceModel& model);

// Reads and checks a .ttm: magic, version (this build reads versions 1..kModelFormatVersion),
// length, CRC, the header's keys, every tensor's name, dtype, shape and place against the
// structure the header describes, and that every value is finite. Throws Error naming the file
// and what was wrong, before returning anything.
InferenceModel read_model_file(const std::string& path);

// The header alone (after the same checks of magic, version and CRC), for `transteleop model`-style
// inspection and for tests.
std::string read_model_header(const std::string& path);

}  // namespace transteleop
