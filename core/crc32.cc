#include "core/crc32.h"

#include <array>
#include <bit>
#include <cstring>

namespace transteleop {

static_assert(std::endian::native == std::endian::little, "crc32_update assumes a little-endian host");

uint32_t crc32_update(uint32_t crc, const uint8_t* data, size_t size) {
  // Slicing-by-8 over the reflected polynomial 0xEDB88320: table[0] is the byte-wise table
  // (CRC of one byte), table[k][n] = the CRC contribution of byte n followed by k zero bytes,
  // so eight bytes are folded per step with eight lookups.
  static const auto table = [] {
    std::array<std::array<uint32_t, 256>, 8> t{};
    for (uint32_t n = 0; n < 256; ++n) {
      uint32_t c = n;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[0][n] = c;
    }
    for (int k = 1; k < 8; ++k)
      for (uint32_t n = 0; n < 256; ++n) t[k][n] = (t[k - 1][n] >> 8) ^ t[0][t[k - 1][n] & 0xFFu];
    return t;
  }();
  crc = ~crc;
  while (size >= 8) {
    uint32_t one = 0, two = 0;
    std::memcpy(&one, data, 4);  // little-endian host (static_assert above)
    std::memcpy(&two, data + 4, 4);
    one ^= crc;
    crc = table[7][one & 0xFFu] ^ table[6][(one >> 8) & 0xFFu] ^ table[5][(one >> 16) & 0xFFu] ^
          table[4][one >> 24] ^ table[3][two & 0xFFu] ^ table[2][(two >> 8) & 0xFFu] ^
          table[1][(two >> 16) & 0xFFu] ^ table[0][two >> 24];
    data += 8;
    size -= 8;
  }
  for (; size > 0; --size, ++data) crc = table[0][(crc ^ *data) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

}  // namespace transteleop
