// SelectableModel: the drag, mixing length and kernel chosen by the configuration at run time
// give the run of the Model with those policies compiled in.
#include <bedload/selectable_policies.hpp>
#include <bedload/simulation.hpp>
#include <cmath>
#include <vector>

#include "support/catch.hpp"
#include "support/grain_state.hpp"
#include "support/small_config.hpp"

using namespace bedload;

using bedload_test::small_config;

TEST_CASE("the policies a configuration selects give the compiled-in Model's run") {
  auto c = small_config();
  c.drag_choice = DragChoice::di_felice;
  c.mixing_length_choice = MixingLengthChoice::prandtl;
  c.kernel_choice = KernelChoice::gaussian;
  using Compiled = PaperModel::with_drag<drag::DiFelice>::with_mixing_length<
      fluid::Prandtl>::with_kernel<averaging::Gaussian>;
  Simulation<SelectableModel> a(c);
  Simulation<Compiled> b(c);
  a.deposit();
  b.deposit();
  for (int k = 0; k < 8; ++k) {
    a.advance_period(2);
    b.advance_period(2);
  }
  REQUIRE(bedload_test::state_by_id(a.grains().particles()) ==
          bedload_test::state_by_id(b.grains().particles()));
  REQUIRE(std::vector<double>(a.column().velocity().begin(), a.column().velocity().end()) ==
          std::vector<double>(b.column().velocity().begin(), b.column().velocity().end()));
  REQUIRE(
      std::vector<double>(a.column().mixing_length().begin(), a.column().mixing_length().end()) ==
      std::vector<double>(b.column().mixing_length().begin(), b.column().mixing_length().end()));
  REQUIRE(a.profile().phi == b.profile().phi);
  REQUIRE(a.drag_impulse_to_grains() == b.drag_impulse_to_grains());
  // The contact stress: the Gaussian kernel's branch shares, slab by slab here and by
  // differences of a cumulative share there, agree to round-off.
  const auto& sa = a.samples().back().profile.contact_stress;
  const auto& sb = b.samples().back().profile.contact_stress;
  REQUIRE(sa.size() == sb.size());
  double largest = 0.0, scale = 0.0;
  for (std::size_t k = 0; k < sa.size(); ++k) {
    largest = std::max(largest, (sa[k] - sb[k]).cwiseAbs().maxCoeff());
    scale = std::max(scale, sb[k].cwiseAbs().maxCoeff());
  }
  CHECK(scale > 0.0);
  CHECK(largest <= 1e-12 * scale);
}

static_assert(PackedDragClosure<drag::SelectableDrag>);

namespace {

// A run of SelectableModel choosing \p choice against the paper's Model with \p Drag compiled in.
template <class Drag>
void same_run_as_compiled(DragChoice choice) {
  auto c = small_config();
  c.drag_choice = choice;
  Simulation<SelectableModel> a(c);
  Simulation<PaperModel::with_drag<Drag>> b(c);
  a.deposit();
  b.deposit();
  for (int k = 0; k < 4; ++k) {
    a.advance_period(1);
    b.advance_period(1);
  }
  REQUIRE(bedload_test::state_by_id(a.grains().particles()) ==
          bedload_test::state_by_id(b.grains().particles()));
  REQUIRE(std::vector<double>(a.column().velocity().begin(), a.column().velocity().end()) ==
          std::vector<double>(b.column().velocity().begin(), b.column().velocity().end()));
  REQUIRE(a.drag_impulse_to_grains() == b.drag_impulse_to_grains());
}

}  // namespace

TEST_CASE("every drag a configuration selects gives its compiled-in Model's bits") {
  // The closures' C_D per cell's hindrance and in SIMD lanes (the paper's, Stokes) or lane by
  // lane (Di Felice, Schiller-Naumann) through SelectableDrag: the bits of each compiled alone.
  same_run_as_compiled<drag::DallavalleRichardsonZaki>(DragChoice::dallavalle_richardson_zaki);
  same_run_as_compiled<drag::DiFelice>(DragChoice::di_felice);
  same_run_as_compiled<drag::SchillerNaumann>(DragChoice::schiller_naumann);
  same_run_as_compiled<drag::Stokes>(DragChoice::stokes);
}

TEST_CASE("the default choices are the paper's policies, and bad ones are refused by name") {
  const SimulationConfig c = small_config();
  CHECK(std::holds_alternative<drag::DallavalleRichardsonZaki>(
      drag::SelectableDrag::from_config(c).closure));
  CHECK(std::holds_alternative<fluid::LiSawamoto>(
      fluid::SelectableMixingLength::from_config(c).model));
  CHECK(
      std::holds_alternative<averaging::Slab>(averaging::SelectableKernel::from_config(c).kernel));
  auto bad = c;
  bad.drag_choice = static_cast<DragChoice>(7);
  REQUIRE_THROWS_WITH(bad.validate(), Catch::Contains("'drag_choice' = 7"));
  bad = c;
  bad.kernel_choice = static_cast<KernelChoice>(2);
  REQUIRE_THROWS_WITH(bad.validate(), Catch::Contains("'kernel_choice' = 2"));
  bad = c;
  bad.mixing_length_choice = MixingLengthChoice::laminar;
  bad.fluctuations = coupling::Fluctuations::discrete_random_walk;
  REQUIRE_THROWS_WITH(Simulation<SelectableModel>(bad),
                      Catch::Contains("'fluctuations'") && Catch::Contains("laminar"));
}
