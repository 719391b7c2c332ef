#include "geometry/fcl_bridge.hpp"

#include <fcl/fcl.h>

#include <limits>

#include "common/throw.hpp"

namespace dtmr::geometry {

struct FclObstacleSet::Impl {
  std::vector<std::shared_ptr<fcl::CollisionGeometryd>> shapes;
  std::vector<fcl::CollisionObjectd> objects;
};

namespace {

// A convex polygon extruded to the prism z in [-1, 1]; a sphere centred at z = 0 then has the
// same distance to it as the disc has to the polygon.
std::shared_ptr<fcl::CollisionGeometryd> MakePrism(const Polygon2& polygon) {
  const int n = static_cast<int>(polygon.size());
  auto vertices = std::make_shared<std::vector<fcl::Vector3d>>();
  for (const auto& p : polygon) vertices->emplace_back(p.x, p.y, -1.0);
  for (const auto& p : polygon) vertices->emplace_back(p.x, p.y, 1.0);
  auto faces = std::make_shared<std::vector<int>>();
  // Bottom (clockwise seen from above, so its normal points down) and top.
  faces->push_back(n);
  for (int i = n - 1; i >= 0; --i) faces->push_back(i);
  faces->push_back(n);
  for (int i = 0; i < n; ++i) faces->push_back(n + i);
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    faces->insert(faces->end(), {4, i, j, n + j, n + i});
  }
  return std::make_shared<fcl::Convexd>(vertices, n + 2, faces);
}

}  // namespace

FclObstacleSet::FclObstacleSet(const Map& map) : impl_(std::make_unique<Impl>()) {
  for (const auto& part : map.obstacle_parts()) {
    impl_->shapes.push_back(MakePrism(part.polygon));
  }
  impl_->objects.reserve(impl_->shapes.size());
  for (const auto& shape : impl_->shapes) {
    impl_->objects.emplace_back(shape, fcl::Transform3d::Identity());
    impl_->objects.back().computeAABB();
  }
}

FclObstacleSet::~FclObstacleSet() = default;
FclObstacleSet::FclObstacleSet(FclObstacleSet&&) noexcept = default;
FclObstacleSet& FclObstacleSet::operator=(FclObstacleSet&&) noexcept = default;

double FclObstacleSet::Distance(const Point2& center, double radius) const {
  DTMR_THROW_UNLESS(radius > 0, "robot radius must be positive, got " << radius);
  auto sphere = std::make_shared<fcl::Sphered>(radius);
  fcl::Transform3d pose = fcl::Transform3d::Identity();
  pose.translation() = fcl::Vector3d(center.x, center.y, 0.0);
  fcl::CollisionObjectd robot(sphere, pose);
  double best = std::numeric_limits<double>::infinity();
  for (const auto& object : impl_->objects) {
    // The default GJK tolerance (1e-6, relative) left errors of ~2e-4 m at 4 m in tests here.
    fcl::DistanceRequestd request;
    request.distance_tolerance = 1e-12;
    request.gjk_solver_type = fcl::GST_INDEP;
    fcl::DistanceResultd result;
    fcl::distance(&robot, &object, request, result);
    best = std::min(best, result.min_distance);
  }
  return best;
}

bool FclObstacleSet::Collides(const Point2& center, double radius) const {
  auto sphere = std::make_shared<fcl::Sphered>(radius);
  fcl::Transform3d pose = fcl::Transform3d::Identity();
  pose.translation() = fcl::Vector3d(center.x, center.y, 0.0);
  fcl::CollisionObjectd robot(sphere, pose);
  for (const auto& object : impl_->objects) {
    fcl::CollisionRequestd request;
    fcl::CollisionResultd result;
    if (fcl::collide(&robot, &object, request, result) > 0) return true;
  }
  return false;
}

}  // namespace dtmr::geometry
