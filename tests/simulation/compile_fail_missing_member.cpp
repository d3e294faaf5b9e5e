// Must NOT compile: the drag closure lacks drag_coefficient(). The build's error shows the
// concept's message (tests/CMakeLists.txt checks for it).
#include <bedload/simulation.hpp>

struct NoCoefficient {
  void validate() const {}
};

struct BrokenModel : bedload::PaperModel {
  using drag = NoCoefficient;
};

int main() {
  bedload::Simulation<BrokenModel> sim(bedload::SimulationConfig{});
  return 0;
}
