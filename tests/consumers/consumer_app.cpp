// A user's program: it only includes the umbrella header and links bedload::bedload.
#include <bedload/bedload.hpp>
#include <cstdio>

int main() {
  try {
    bedload::require_positive("diameter", -1.0);
  } catch (const bedload::Error& e) {
    std::printf("bedload %s works: %s\n", bedload::version_string, e.what());
    return 0;
  }
  return 1;
}
