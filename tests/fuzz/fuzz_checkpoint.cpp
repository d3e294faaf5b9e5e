// libFuzzer target: Simulation::load_checkpoint must refuse any damaged or crafted file with a
// bedload::Error and leave the simulation as it was; it must never crash, read out of bounds
// (AddressSanitizer), overflow (UBSan) or throw anything else. The first input byte picks how
// the rest is used:
//   0: the whole file, as it comes;
//   1: a well-formed container around the bytes (the checksum no longer protects the parser);
//   2: a real checkpoint of a small run with the bytes applied as (offset, xor) edits, then
//      re-wrapped: deep, mostly valid structure with a few wrong lengths, counts and values;
//   3: a real checkpoint cut to a length taken from the bytes, re-wrapped.
#include <unistd.h>
#include <bedload/simulation.hpp>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "checkpoint_bytes.hpp"

namespace {

using Sim = bedload::Simulation<bedload::PaperModel>;

bedload::SimulationConfig config() {
  bedload::SimulationConfig c;
  const double d = c.diameter;
  c.length_x = c.length_y = 3 * d;
  c.layers = 2;
  c.water_depth = 3;
  c.dz = d / 5;
  return c;
}

struct State {
  Sim sim{config()};
  std::vector<unsigned char> good;  // a checkpoint of sim
  std::filesystem::path file;
  double time = 0.0;
  State() {
    sim.deposit();
    sim.advance_period();
    file = std::filesystem::temp_directory_path() /
           ("bedload_fuzz_checkpoint_" + std::to_string(::getpid()) + ".bin");
    sim.save_checkpoint(file);
    good = bedload_test::read_bytes(file);
    time = sim.time();
  }
};

State& state() {
  static State s;
  return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  State& s = state();
  if (size == 0) return 0;
  const std::vector<unsigned char> rest(data + 1, data + size);
  std::vector<unsigned char> file;
  switch (data[0] % 4) {
    case 0:
      file = rest;
      break;
    case 1:
      file = bedload_test::wrap(rest, Sim::checkpoint_version);
      break;
    case 2: {
      auto payload = bedload_test::payload_of(s.good);
      for (std::size_t k = 0; k + 4 < rest.size(); k += 5) {
        std::uint32_t offset = 0;
        std::memcpy(&offset, rest.data() + k, 4);
        payload[offset % payload.size()] ^= rest[k + 4];
      }
      file = bedload_test::wrap(payload, Sim::checkpoint_version);
      break;
    }
    default: {
      auto payload = bedload_test::payload_of(s.good);
      std::uint32_t cut = 0;
      if (!rest.empty()) std::memcpy(&cut, rest.data(), std::min<std::size_t>(4, rest.size()));
      payload.resize(cut % (payload.size() + 1));
      file = bedload_test::wrap(payload, Sim::checkpoint_version);
      break;
    }
  }
  bedload_test::write_bytes(s.file, file);
  try {
    s.sim.load_checkpoint(s.file);
  } catch (const bedload::Error&) {
    // Refused: the simulation must be as it was.
    if (s.sim.time() != s.time) __builtin_trap();
    return 0;
  }
  // Accepted (an edit that changed nothing, or only values): the state must pass the watchdog
  // and a period must run (or stop with the watchdog's error, never crash). Then restore.
  s.sim.check_health();
  try {
    s.sim.advance_period();
  } catch (const bedload::Error&) {
  }
  bedload_test::write_bytes(s.file, s.good);
  s.sim.load_checkpoint(s.file);
  return 0;
}
