#pragma once
// Build checkpoint files byte by byte, for the tests and the fuzzer that feed damaged or
// crafted checkpoints to Simulation::load_checkpoint.
#include <bedload/io/binary.hpp>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

namespace bedload_test {

inline std::vector<unsigned char> read_bytes(const std::filesystem::path& f) {
  std::ifstream in(f, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void write_bytes(const std::filesystem::path& f, const std::vector<unsigned char>& b) {
  std::ofstream out(f, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

/// The payload of a checkpoint file (between the 20-byte header and the 8-byte checksum).
inline std::vector<unsigned char> payload_of(const std::vector<unsigned char>& file) {
  if (file.size() < 28) return {};
  return {file.begin() + 20, file.end() - 8};
}

/// A well-formed container (signature, version, size, checksum) around any payload, so that
/// the reader's structural checks, not the checksum, decide.
inline std::vector<unsigned char> wrap(const std::vector<unsigned char>& payload,
                                       std::uint32_t version) {
  std::vector<unsigned char> out(bedload::io::BinaryWriter::magic,
                                 bedload::io::BinaryWriter::magic + 8);
  const std::uint64_t size = payload.size();
  const std::uint64_t sum = bedload::io::fnv1a(payload.data(), payload.size());
  auto append = [&](const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    out.insert(out.end(), c, c + n);
  };
  append(&version, sizeof version);
  append(&size, sizeof size);
  out.insert(out.end(), payload.begin(), payload.end());
  append(&sum, sizeof sum);
  return out;
}

}  // namespace bedload_test
