// libFuzzer target: the command-line parser of bedload_rheometer (examples/rheometer_options.hpp)
// must answer any argument list with options or an exit status and a message: no crash, no
// sanitizer report, no exception escaping, nothing written. The input is split at newlines into
// at most 32 arguments (other bytes, NUL included, stay in the arguments).
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "../../examples/rheometer_options.hpp"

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
    // A refusal must say something (--help and friends exit 0 and print the help).
    if (out.str().empty() && err.str().empty()) __builtin_trap();
    (void)status;
  } else {
    // Accepted: the configuration must pass its own validation again.
    std::get<bedload_rheometer::Options>(result).c.validate();
  }
  return 0;
}
