#pragma once
// The CRC unitree_sdk2 puts in LowCmd_ / LowState_, and the C struct layout it is computed over.

#include <cstdint>
#include <span>
#include <vector>

#include "omnidp/robot/unitree_types.hpp"

namespace omnidp::robot {

inline constexpr size_t kLowCommandBytes = 1004;  // sizeof(unitree_hg LowCmd_) in C
inline constexpr size_t kLowStateBytes = 2092;    // sizeof(unitree_hg LowState_) in C

/// Unitree's crc32_core: CRC-32 polynomial 0x04C11DB7, init 0xFFFFFFFF, no final XOR, each
/// 32-bit word fed most significant bit first.
uint32_t unitree_crc32(std::span<const uint32_t> words);

/// The message laid out as unitree_sdk2's C struct (natural alignment, little-endian, zero
/// padding), as 32-bit words including the trailing crc word.
std::vector<uint32_t> struct_words(const LowCommand& cmd);
std::vector<uint32_t> struct_words(const LowState& state);

/// CRC over every word but the last (the crc field itself), as the SDK computes it.
uint32_t compute_crc(const LowCommand& cmd);
uint32_t compute_crc(const LowState& state);

}  // namespace omnidp::robot
