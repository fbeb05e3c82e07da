#pragma once
/// @file protocol.hpp
/// The software-in-the-loop wire format between `pamctl rt --hardware udp` (the loop) and
/// `pamctl plant-server` (the plant), one UDP datagram per packet. Version 1, little-endian,
/// no padding; docs/realtime.md "Protocol" is the reference for other implementations.
///
///   offset size  field
///    0     4     magic    "PMCL"
///    4     1     version  1
///    5     1     type     1 hello, 2 welcome, 3 command, 4 state, 5 bye, 6 refused
///    6     2     count    number of values (≤ kMaxValues)
///    8     4     seq      sample index k (command: the loop's sample; state: the plant's)
///   12     4     ack      command: the state seq it was computed from; state: the newest command seq received
///   16     4     flags    state: bit 0 the server holds the safe state, bit 1 the values carry ground truth;
///                         command: bit 0 this is the safe command; bits 8 + 2j, 9 + 2j joint j's
///                         safety valve (0 hold, 1 vent, 2 equalise; joints 0–7; a version-1 peer
///                         that predates them sends 0: hold)
///   20     4     hold_us  state: µs between receiving command `ack` and sending this packet (RTT correction)
///   24     8     t        sample time [s] (IEEE 754 binary64)
///   32     8·count values  binary64 each (layouts below)
///   32+8·count 4  crc      CRC-32 (ISO-HDLC: zlib's, Boost.CRC crc_32_type) of every byte before it
///
/// Layouts: hello = {period [s], joints, state values, command values, lockstep (0/1)}; welcome
/// = {state values, command values, truth values, missed_commands}; command = the command
/// interfaces in order; state = the state interfaces in order, then (flag bit 1) the true q, q̇
/// and the plant's internals; refused = {reason code}; bye = {}.
/// encode and decode allocate nothing and throw nothing.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "pamctl/types.hpp"

namespace pamctl::hw::wire {

inline constexpr std::uint8_t kVersion = 1;
inline constexpr std::size_t kHeaderBytes = 32;
inline constexpr std::size_t kMaxValues = 256;
inline constexpr std::size_t kMaxPacketBytes = kHeaderBytes + 8 * kMaxValues + 4;

enum class PacketType : std::uint8_t { Hello = 1, Welcome = 2, Command = 3, State = 4, Bye = 5, Refused = 6 };
[[nodiscard]] const char* to_string(PacketType t) noexcept;

inline constexpr std::uint32_t kStateSafe = 1u << 0;    ///< state: the server applies the safe state
inline constexpr std::uint32_t kStateTruth = 1u << 1;   ///< state: ground truth follows the states
inline constexpr std::uint32_t kCommandSafe = 1u << 0;  ///< command: the loop's safe command
inline constexpr std::uint32_t kNoAck = 0xFFFFFFFFu;    ///< ack: nothing received yet
inline constexpr std::size_t kSafetyShift = 8;          ///< command: joint j's safety valve at bits 8 + 2j
inline constexpr std::size_t kSafetyJoints = 8;         ///< … for joints 0–7

/// Command flags: joint j's safety valve position `a` (j ≥ kSafetyJoints: 0).
[[nodiscard]] constexpr std::uint32_t safety_flag(std::size_t j, SafeAction a) noexcept {
  return j < kSafetyJoints ? static_cast<std::uint32_t>(a) << (kSafetyShift + 2 * j) : 0u;
}
/// Joint j's safety valve position in command flags (the unused code 3, and j ≥ kSafetyJoints: hold).
[[nodiscard]] constexpr SafeAction safety_of(std::uint32_t flags, std::size_t j) noexcept {
  if (j >= kSafetyJoints) return SafeAction::Hold;
  const std::uint32_t v = (flags >> (kSafetyShift + 2 * j)) & 3u;
  return v == 1u ? SafeAction::Vent : v == 2u ? SafeAction::Equalise : SafeAction::Hold;
}

/// Why the server refused a hello (refused packet, values[0]).
enum class RefuseReason : std::uint8_t { Layout = 1, Period = 2, Mode = 3, Busy = 4 };

struct Packet {
  PacketType type = PacketType::State;
  std::uint16_t count = 0;
  std::uint32_t seq = 0, ack = kNoAck, flags = 0, hold_us = 0;
  double t = 0.0;
  std::array<double, kMaxValues> values{};
  [[nodiscard]] std::span<const double> data() const noexcept { return {values.data(), count}; }
};

enum class DecodeStatus : std::uint8_t {
  Ok,
  TooShort,
  BadMagic,
  BadVersion,
  BadType,
  BadCount,
  BadLength,
  BadChecksum
};
[[nodiscard]] const char* to_string(DecodeStatus s) noexcept;

/// Bytes of a packet with `count` values.
[[nodiscard]] constexpr std::size_t packet_bytes(std::size_t count) noexcept { return kHeaderBytes + 8 * count + 4; }
/// Writes p into out; returns the bytes written, 0 when out is too small or count > kMaxValues.
std::size_t encode(const Packet& p, std::span<std::uint8_t> out) noexcept;
/// Reads a datagram. Only Ok fills p completely; every other status names the first problem.
DecodeStatus decode(std::span<const std::uint8_t> in, Packet& p) noexcept;
/// CRC-32 (ISO-HDLC) of bytes.
[[nodiscard]] std::uint32_t crc32(std::span<const std::uint8_t> bytes) noexcept;

}  // namespace pamctl::hw::wire
