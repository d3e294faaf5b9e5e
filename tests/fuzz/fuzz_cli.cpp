// libFuzzer target: the command-line parser of bedload_rheometer (examples/rheometer_options.hpp)
// must answer any argument list with options or an exit status and a message: no crash, no
// sanitizer report, no exception escaping, nothing written. The input is split at newlines into
// at most 32 arguments (other bytes, NUL included, stay in the arguments).
//
// A refusal exits non-zero with a message on stderr; exit 0 without options is the help, on
// stdout. The fuzzer runs in an empty directory of its own, which must stay empty: parsing
// writes nothing, so a relative --out (or any other path) never appears.
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "../../examples/rheometer_options.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("bedload_fuzz_cli_" + std::to_string(static_cast<long>(::getpid())));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::filesystem::current_path(dir);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> args{"bedload_rheometer"};
  std::string current;
  for (std::size_t i = 0; i < size && args.size() < 33; ++i) {
    if (data[i] == '\n') {
      args.push_back(current);
      current.clear();
    } else {
      current.push_back(static_cast<char>(data[i]));  // a NUL ends the C string: fine
    }
  }
  if (args.size() < 33) args.push_back(current);
  std::vector<const char*> argv;
  for (const auto& a : args)
    argv.push_back(a.c_str());
  std::ostringstream out, err;
  const auto result =
      bedload_rheometer::parse_options(static_cast<int>(argv.size()), argv.data(), out, err);
  if (const int* status = std::get_if<int>(&result)) {
    if (*status == 0) {
      if (out.str().empty()) __builtin_trap();  // exit 0 without options: the help, printed
    } else if (err.str().empty()) {
      __builtin_trap();  // a refusal names what it refuses
    }
  } else {
    // Accepted: the configuration must pass its own validation again.
    std::get<bedload_rheometer::Options>(result).c.validate();
  }
  if (!std::filesystem::is_empty(std::filesystem::current_path())) __builtin_trap();
  return 0;
}
