/* Values the interop peers exchange, as exact functions of a sequence number and a field id,
 * shared by the CycloneDDS peer (C) and the Fast DDS side (C++). */
#ifndef OMNIDP_TESTS_INTEROP_PATTERN_H
#define OMNIDP_TESTS_INTEROP_PATTERN_H
#include <stdint.h>

static inline float pattern_f(uint32_t seq, uint32_t field) {
  return (float)((seq * 7u + field * 13u) % 1000u) / 100.0f - 5.0f;
}
static inline uint32_t pattern_u(uint32_t seq, uint32_t field) {
  return seq * 2654435761u + field * 40503u;
}
static inline int16_t pattern_i16(uint32_t seq, uint32_t field) {
  return (int16_t)((seq + field * 3u) % 200u) - 100;
}
static inline uint8_t pattern_u8(uint32_t seq, uint32_t field) {
  return (uint8_t)((seq * 31u + field) & 0xFFu);
}
/* Every 50th state the peer sends a wrong CRC, and at another phase a NaN with a right CRC. */
static inline int pattern_bad_crc(uint32_t seq) { return seq % 50u == 49u; }
static inline int pattern_nan(uint32_t seq) { return seq % 50u == 24u; }
#endif
