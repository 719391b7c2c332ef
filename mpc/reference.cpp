#include "mpc/reference.hpp"

#include <algorithm>
#include <cmath>

#include "common/throw.hpp"
#include "mpc/unicycle.hpp"

namespace dtmr::mpc {

Reference Reference::Path(std::vector<geometry::Point2> points, double speed) {
  DTMR_THROW_UNLESS(points.size() >= 2, "a path needs at least two points, got " << points.size());
  DTMR_THROW_UNLESS(speed > 0 && std::isfinite(speed),
                    "reference speed must be > 0, got " << speed);
  Reference r;
  r.points_ = std::move(points);
  r.speed_ = speed;
  r.cumulative_.push_back(0.0);
  for (std::size_t i = 1; i < r.points_.size(); ++i) {
    const double d =
        std::hypot(r.points_[i].x - r.points_[i - 1].x, r.points_[i].y - r.points_[i - 1].y);
    DTMR_THROW_UNLESS(d > 0, "path points " << i - 1 << " and " << i << " coincide");
    r.cumulative_.push_back(r.cumulative_.back() + d);
  }
  r.total_ = r.cumulative_.back();
  return r;
}

Reference Reference::Ellipse(geometry::Point2 center, double a, double b, double rotation,
                             double period, double phase, int segments) {
  DTMR_THROW_UNLESS(a > 0 && b > 0, "ellipse semi-axes must be > 0, got " << a << ", " << b);
  DTMR_THROW_UNLESS(period > 0, "ellipse period must be > 0, got " << period);
  DTMR_THROW_UNLESS(segments >= 16, "ellipse needs at least 16 segments");
  std::vector<geometry::Point2> pts;
  const double c = std::cos(rotation), s = std::sin(rotation);
  for (int i = 0; i <= segments; ++i) {
    const double u = phase + 2.0 * M_PI * (i % segments) / segments;
    const double ex = a * std::cos(u), ey = b * std::sin(u);
    pts.push_back({center.x + c * ex - s * ey, center.y + s * ex + c * ey});
  }
  Reference r = Path(pts, 1.0);
  r.closed_ = true;
  r.speed_ = r.total_ / period;
  return r;
}

double Reference::Wrap(double s) const {
  if (!closed_) return std::clamp(s, 0.0, total_);
  double w = std::fmod(s, total_);
  return w < 0 ? w + total_ : w;
}

std::size_t Reference::SegmentAt(double s) const {
  const auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), s);
  std::size_t i =
      it == cumulative_.begin() ? 0 : static_cast<std::size_t>(it - cumulative_.begin()) - 1;
  return std::min(i, points_.size() - 2);
}

geometry::Point2 Reference::PointAt(double s) const {
  s = Wrap(s);
  const std::size_t i = SegmentAt(s);
  const double len = cumulative_[i + 1] - cumulative_[i];
  const double t = (s - cumulative_[i]) / len;
  return {points_[i].x + t * (points_[i + 1].x - points_[i].x),
          points_[i].y + t * (points_[i + 1].y - points_[i].y)};
}

double Reference::HeadingAt(double s) const {
  const std::size_t i = SegmentAt(Wrap(s));
  return std::atan2(points_[i + 1].y - points_[i].y, points_[i + 1].x - points_[i].x);
}

ReferenceSample Reference::At(double t) const {
  const double s_raw = speed_ * std::max(t, 0.0);
  const bool finished = !closed_ && s_raw >= total_;
  const double s = Wrap(s_raw);
  const geometry::Point2 p = PointAt(s);
  ReferenceSample r;
  r.x = p.x;
  r.y = p.y;
  r.theta = HeadingAt(finished ? total_ - 1e-9 : s);
  r.v = finished ? 0.0 : speed_;
  r.finished = finished;
  // Turn rate from the heading change over the next short stretch (zero on straight segments).
  const double ds = std::min(0.05 * speed_ + 1e-3, 0.25);
  r.omega = finished ? 0.0 : WrapAngle(HeadingAt(s + ds) - r.theta) / ds * speed_;
  return r;
}

double Reference::Project(const geometry::Point2& p, double s_min, double s_max) const {
  double best_s = closed_ ? s_min : Wrap(s_min);
  double best_d = INFINITY;
  // Visit the segments that overlap [s_min, s_max]; each gives its own nearest point.
  const double span = std::min(s_max - s_min, closed_ ? total_ : s_max - s_min);
  const int n = static_cast<int>(points_.size()) - 1;
  for (int k = 0; k < n; ++k) {
    const double a = cumulative_[k], b = cumulative_[k + 1];
    // Shift the window for closed paths so that it overlaps this segment if it can.
    double lo = s_min, hi = s_min + span;
    if (closed_) {
      while (hi < a) {
        lo += total_;
        hi += total_;
      }
      while (lo > b) {
        lo -= total_;
        hi -= total_;
      }
    }
    const double from = std::max(a, lo), to = std::min(b, hi);
    if (from > to) continue;
    const auto& p0 = points_[k];
    const auto& p1 = points_[k + 1];
    const double len = b - a;
    const double dx = (p1.x - p0.x) / len, dy = (p1.y - p0.y) / len;
    const double proj = std::clamp(a + (p.x - p0.x) * dx + (p.y - p0.y) * dy, from, to);
    const double qx = p0.x + (proj - a) * dx, qy = p0.y + (proj - a) * dy;
    const double d = std::hypot(p.x - qx, p.y - qy);
    if (d < best_d) {
      best_d = d;
      best_s = proj - (lo - s_min);  // back into the caller's (unwrapped) window
    }
  }
  return best_s;
}

}  // namespace dtmr::mpc
