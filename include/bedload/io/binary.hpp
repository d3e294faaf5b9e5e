#pragma once
/// \file
/// \brief A small versioned, checksummed binary container for checkpoints, written atomically.

#include <bedload/core/error.hpp>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <system_error>
#include <type_traits>
#include <utility>
#include <vector>

namespace bedload::io {

/// \brief FNV-1a 64-bit hash of \p n bytes: the checkpoint checksum.
inline std::uint64_t fnv1a(const unsigned char* data, std::size_t n) noexcept {
  std::uint64_t h = 1469598103934665603ull;
  for (std::size_t i = 0; i < n; ++i)
    h = (h ^ data[i]) * 1099511628211ull;
  return h;
}

/// \brief Write \p path through a temporary file PATH.tmp renamed into place, so that a crash
/// while writing never leaves a partial file under the name: \p write(out) fills the binary
/// stream. \p what ("checkpoint ", or "") names the file in the errors. Throws Error.
template <class Write>
void write_atomically(const std::filesystem::path& path, const std::string& what, Write&& write) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw Error("bedload: cannot write " + what + "'" + tmp.string() + "'");
    write(out);
    out.flush();
    if (!out) throw Error("bedload: writing " + what + "'" + tmp.string() + "' failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    throw Error("bedload: cannot rename '" + tmp.string() + "' to '" + path.string() +
                "': " + ec.message());
  }
}

/// \brief Appends trivially copyable values and vectors of them to a byte buffer.
class BinaryWriter {
 public:
  /// \brief Append one value.
  template <class T>
  void put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>,
                  "checkpointed values must be trivially copyable");
    const auto* p = reinterpret_cast<const unsigned char*>(&value);
    m_bytes.insert(m_bytes.end(), p, p + sizeof(T));
  }
  /// \brief Append a vector: its length, then its elements.
  template <class T>
  void put(const std::vector<T>& values) {
    static_assert(std::is_trivially_copyable_v<T>,
                  "checkpointed values must be trivially copyable");
    put(static_cast<std::uint64_t>(values.size()));
    const auto* p = reinterpret_cast<const unsigned char*>(values.data());
    m_bytes.insert(m_bytes.end(), p, p + values.size() * sizeof(T));
  }
  /// \brief Append the bytes of values that are bitwise copyable without being trivially
  /// copyable in the language's sense (structs of Eigen fixed-size vectors, say).
  template <class T>
  void put_raw(const std::vector<T>& values) {
    put(static_cast<std::uint64_t>(values.size()));
    const auto* p = reinterpret_cast<const unsigned char*>(values.data());
    m_bytes.insert(m_bytes.end(), p, p + values.size() * sizeof(T));
  }
  /// \brief The bytes written so far.
  [[nodiscard]] const std::vector<unsigned char>& bytes() const noexcept { return m_bytes; }

  /// \brief Write "BEDLOADC", the format \p version, the payload size, the payload and its
  /// checksum to \p path through a temporary file renamed into place, so that a crash while
  /// writing never destroys the previous file.
  void write_file(const std::filesystem::path& path, std::uint32_t version) const {
    write_atomically(path, "checkpoint ", [&](std::ofstream& out) {
      const std::uint64_t size = m_bytes.size();
      const std::uint64_t sum = fnv1a(m_bytes.data(), m_bytes.size());
      out.write(magic, 8);
      out.write(reinterpret_cast<const char*>(&version), sizeof version);
      out.write(reinterpret_cast<const char*>(&size), sizeof size);
      out.write(reinterpret_cast<const char*>(m_bytes.data()), static_cast<std::streamsize>(size));
      out.write(reinterpret_cast<const char*>(&sum), sizeof sum);
    });
  }

  /// \brief The file signature.
  static constexpr char magic[9] = "BEDLOADC";

 private:
  std::vector<unsigned char> m_bytes;
};

/// \brief The format version in the head of \p path, if it is a bedload checkpoint at all
/// (nothing for a file that is missing, unreadable or of another kind): a reader that takes one
/// format names the others in its refusal.
inline std::optional<std::uint32_t> checkpoint_format(const std::filesystem::path& path) {
  std::ifstream probe(path, std::ios::binary);
  char magic[8] = {};
  std::uint32_t version = 0;
  if (probe.read(magic, 8) && probe.read(reinterpret_cast<char*>(&version), sizeof version) &&
      std::memcmp(magic, BinaryWriter::magic, 8) == 0)
    return version;
  return std::nullopt;
}

/// \brief Reads what a BinaryWriter wrote, refusing any file that is not one, of another format
/// version, truncated or corrupt.
class BinaryReader {
 public:
  /// \brief Read and check \p path; throws Error saying what is wrong with it.
  BinaryReader(const std::filesystem::path& path, std::uint32_t expected_version)
      : m_name(path.string()) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error("bedload: cannot open checkpoint '" + m_name + "'");
    std::vector<unsigned char> file((std::istreambuf_iterator<char>(in)),
                                    std::istreambuf_iterator<char>());
    const std::size_t head = 8 + sizeof(std::uint32_t) + sizeof(std::uint64_t);
    if (file.size() < head || std::memcmp(file.data(), BinaryWriter::magic, 8) != 0) {
      throw Error("bedload: '" + m_name + "' is not a bedload checkpoint");
    }
    std::uint32_t version = 0;
    std::uint64_t size = 0;
    std::memcpy(&version, file.data() + 8, sizeof version);
    std::memcpy(&size, file.data() + 12, sizeof size);
    if (version != expected_version) {
      throw Error("bedload: checkpoint '" + m_name + "' has format version " +
                  std::to_string(version) + ", this program reads version " +
                  std::to_string(expected_version));
    }
    if (file.size() != head + size + sizeof(std::uint64_t)) {
      throw Error("bedload: checkpoint '" + m_name + "' is truncated or has trailing bytes (" +
                  std::to_string(file.size()) + " bytes, expected " +
                  std::to_string(head + size + sizeof(std::uint64_t)) + ")");
    }
    std::uint64_t sum = 0;
    std::memcpy(&sum, file.data() + head + size, sizeof sum);
    if (sum != fnv1a(file.data() + head, size)) {
      throw Error("bedload: checkpoint '" + m_name + "' is corrupt (checksum mismatch)");
    }
    m_bytes.assign(file.begin() + static_cast<std::ptrdiff_t>(head),
                   file.begin() + static_cast<std::ptrdiff_t>(head + size));
  }

  /// \brief Read a payload already in memory (what BinaryWriter::bytes() held), with \p name (the
  /// file's path) in the messages: a part of a checkpoint handed on by the process that read
  /// the file, which checked it whole.
  BinaryReader(std::string name, std::vector<unsigned char> payload)
      : m_name(std::move(name)), m_bytes(std::move(payload)) {}

  /// \brief Read one value.
  template <class T>
  void get(T& value) {
    static_assert(std::is_trivially_copyable_v<T>,
                  "checkpointed values must be trivially copyable");
    need(sizeof(T));
    std::memcpy(&value, m_bytes.data() + m_pos, sizeof(T));
    m_pos += sizeof(T);
  }
  /// \brief Read a vector.
  template <class T>
  void get(std::vector<T>& values) {
    std::uint64_t n = 0;
    get(n);
    if (n > (m_bytes.size() - m_pos) / (sizeof(T) == 0 ? 1 : sizeof(T))) {
      throw Error("bedload: checkpoint '" + m_name + "' is malformed (a length runs past its end)");
    }
    values.resize(n);
    if (n > 0)
      std::memcpy(values.data(), m_bytes.data() + m_pos, n * sizeof(T));  // data() may be null
    m_pos += n * sizeof(T);
  }
  /// \brief Read what put_raw() wrote.
  template <class T>
  void get_raw(std::vector<T>& values) {
    std::uint64_t n = 0;
    get(n);
    if (n > (m_bytes.size() - m_pos) / sizeof(T)) {
      throw Error("bedload: checkpoint '" + m_name + "' is malformed (a length runs past its end)");
    }
    values.resize(n);
    if (n > 0)
      std::memcpy(static_cast<void*>(values.data()), m_bytes.data() + m_pos, n * sizeof(T));
    m_pos += n * sizeof(T);
  }
  /// \brief Leave what is left unread (the file was checked whole when it was opened): for a
  /// reader that takes the library's part of a checkpoint and not its writer's own state.
  void skip_rest() noexcept { m_pos = m_bytes.size(); }

  /// \brief How the messages name what is read: "checkpoint 'PATH'".
  [[nodiscard]] std::string name() const { return "checkpoint '" + m_name + "'"; }

  /// \brief Throw unless everything was read.
  void finish() const {
    if (m_pos != m_bytes.size())
      throw Error("bedload: checkpoint '" + m_name + "' is malformed (extra data)");
  }

 private:
  void need(std::size_t n) const {
    if (m_bytes.size() - m_pos < n)
      throw Error("bedload: checkpoint '" + m_name + "' is malformed (too short)");
  }
  std::string m_name;
  std::vector<unsigned char> m_bytes;
  std::size_t m_pos = 0;
};

}  // namespace bedload::io
