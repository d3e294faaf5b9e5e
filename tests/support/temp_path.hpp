#pragma once
// A scratch path for a test, unique to its process: builds tested side by side on one machine
// (the sanitizer and ThreadSanitizer presets, say) never write one another's files.

#include <unistd.h>

#include <filesystem>
#include <string>

namespace bedload_test {

/// \brief The system's temporary directory / NAME's stem, "_", the process id, NAME's extension.
inline std::filesystem::path temp_path(const std::string& name) {
  const std::filesystem::path p(name);
  return std::filesystem::temp_directory_path() /
         (p.stem().string() + "_" + std::to_string(static_cast<long>(::getpid())) +
          p.extension().string());
}

}  // namespace bedload_test
