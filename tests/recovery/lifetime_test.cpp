// recovery::Model's copy and move behaviour: the boundary-distance query keeps a reference to the
// model's tree, which must stay valid when the model is moved (it pointed at the moved-from tree).
#include <gtest/gtest.h>

#include <string>
#include <type_traits>
#include <utility>

#include "geometry/clearance.hpp"
#include "mpc/pure_pursuit.hpp"
#include "recovery/model.hpp"
#include "recovery/recovery_loop.hpp"
#include "sim/controller_factory.hpp"
#include "sim/plant.hpp"

namespace dtmr::recovery {
namespace {

Model MakeModel() {
  trees::SampleSet s;
  s.controller_names = {"c0"};
  s.label_names = {"f1", "nominal"};
  for (int i = 0; i < 20; ++i)
    s.Add({i < 10 ? -1.0 - 0.1 * i : 1.0 + 0.1 * i, 0.0, 0.0}, 0, i < 10);
  trees::TreeOptions o;
  trees::DecisionTree tree = trees::DecisionTree::Fit(s, o);
  reach::DeviationRecorder recorder(2);
  recorder.AddEpisode("c0", "nominal", {{{0, 0}, {0, 0}, {0, 0}}, {}, {}},
                      {{0, 0}, {0, 0}, {0, 0}});
  auto bounds = reach::DeviationBounds::Estimate(recorder, reach::BoundsOptions{});
  return Model(std::move(tree), std::move(s), std::move(bounds), PlausibleSetCalibration(), 3, 1,
               0.5);
}

static_assert(!std::is_copy_constructible_v<Model> && !std::is_copy_assignable_v<Model>);
static_assert(std::is_move_constructible_v<Model> && std::is_move_assignable_v<Model>);
// Query objects that keep a reference to a tree are neither copied nor moved, and cannot bind a
// temporary tree.
static_assert(!std::is_copy_constructible_v<trees::BoundaryDistanceQuery>);
static_assert(!std::is_move_constructible_v<trees::BoundaryDistanceQuery>);
static_assert(!std::is_constructible_v<trees::BoundaryDistanceQuery, trees::DecisionTree&&,
                                       const trees::Metric&>);

// `MakeController(LoadScenario(f), "c0")` does not compile: the controller would keep a
// reference into the destroyed scenario.
template <class S>
concept MakesAController = requires(S&& s) {
  sim::MakeController(std::forward<S>(s), std::string("c0"));
};
static_assert(MakesAController<const sim::Scenario&>);
static_assert(MakesAController<sim::Scenario&>);
static_assert(!MakesAController<sim::Scenario>);
static_assert(!MakesAController<sim::Scenario&&>);
static_assert(!std::is_constructible_v<sim::Plant, sim::Scenario&&, mpc::FailureModel, double,
                                       const mpc::State&, std::uint64_t>);
static_assert(std::is_constructible_v<sim::Plant, const sim::Scenario&, mpc::FailureModel, double,
                                      const mpc::State&, std::uint64_t>);
static_assert(!std::is_constructible_v<geometry::ClearanceField, geometry::Map&&>);
static_assert(
    !std::is_constructible_v<mpc::PurePursuit, std::string, mpc::Reference&&,
                             const mpc::RobotLimits&, mpc::FailureModel, mpc::PurePursuitOptions>);
// Identities: controllers, policies (the recovery loop included) and plants are never copied or
// moved.
static_assert(!std::is_copy_constructible_v<mpc::PurePursuit> &&
              !std::is_move_constructible_v<mpc::PurePursuit>);
static_assert(!std::is_copy_constructible_v<RecoveryLoop> &&
              !std::is_move_constructible_v<RecoveryLoop>);
static_assert(!std::is_copy_constructible_v<sim::Plant> &&
              !std::is_move_constructible_v<sim::Plant>);
static_assert(!std::is_copy_constructible_v<trees::KnnPerturbation> &&
              std::is_move_constructible_v<trees::KnnPerturbation>);

void ExpectBoundaryUsesOwnTree(const Model& m) {
  ASSERT_EQ(static_cast<int>(m.tree().nodes().size()), 3);
  EXPECT_EQ(&m.boundary().tree(), &m.tree());
  EXPECT_EQ(static_cast<int>(m.boundary().tree().nodes().size()), 3);
  const double x[3] = {-0.5, 0, 0};
  trees::BoundaryResult r;
  m.boundary().Query(x, 0, &r);
  EXPECT_EQ(m.tree().label_names()[r.label], "nominal");  // dx < 0 is nominal in MakeModel
  EXPECT_EQ(m.tree().label_names()[r.nearest_other_label], "f1");
  EXPECT_GT(r.distance, 0);
}

TEST(ModelLifetimeTest, AMovedModelQueriesItsOwnTree) {
  Model m = MakeModel();
  ExpectBoundaryUsesOwnTree(m);
  Model moved = std::move(m);
  ExpectBoundaryUsesOwnTree(moved);
  Model assigned = MakeModel();
  assigned = std::move(moved);
  ExpectBoundaryUsesOwnTree(assigned);
}

}  // namespace
}  // namespace dtmr::recovery
