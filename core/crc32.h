// CRC-32 of a byte range: the shards' per-sample checksum, the checkpoints' and the config
// digests of the run records.
#pragma once

#include <cstddef>
#include <cstdint>

namespace transteleop {

// CRC-32 (IEEE 802.3 polynomial, reflected, init and final xor 0xFFFFFFFF: the zlib / PNG CRC).
// `crc` continues a previous call: crc32_update(crc32_update(0, a), b) = CRC of a then b.
uint32_t crc32_update(uint32_t crc, const uint8_t* data, size_t size);

}  // namespace transteleop
