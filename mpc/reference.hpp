#pragma once
// The reference task: a polyline path traversed at a constant speed (start -> waypoints -> goal),
// or a closed ellipse patrol. Time-parameterised for the tracking MPC (At),
// arc-length-parameterised for path followers (Project, PointAt).
#include <vector>

#include "geometry/polygon.hpp"

namespace dtmr::mpc {

struct ReferenceSample {
  double x = 0, y = 0, theta = 0;  // position and path heading
  double v = 0, omega = 0;         // feed-forward speed and turn rate
  // The open path has ended: the sample holds its last point at rest, and `theta` is only the
  // last segment's direction (no heading the robot must take there).
  bool finished = false;
};

class Reference {
 public:
  // Open path through `points` (at least two, consecutive points distinct) at `speed` m/s; after
  // the end the reference holds the last point with zero speed.
  static Reference Path(std::vector<geometry::Point2> points, double speed);
  // Closed ellipse centred at `center` with semi-axes (a, b), rotated by `rotation`, driven
  // anticlockwise once per `period` seconds, starting at angle `phase`; sampled with `segments`
  // chords (the chord error is below a (1 - cos(pi / segments)) for a >= b).
  static Reference Ellipse(geometry::Point2 center, double a, double b, double rotation,
                           double period, double phase, int segments = 720);

  ReferenceSample At(double t) const;
  double speed() const { return speed_; }
  double length() const { return total_; }
  bool closed() const { return closed_; }
  const std::vector<geometry::Point2>& points() const { return points_; }
  geometry::Point2 end() const { return points_.back(); }

  // Arc length of the point of the path nearest to p, searched within [s_min, s_max] (for closed
  // paths the window may wrap).
  double Project(const geometry::Point2& p, double s_min, double s_max) const;
  geometry::Point2 PointAt(double s) const;
  double HeadingAt(double s) const;

 private:
  double Wrap(double s) const;
  std::size_t SegmentAt(double s) const;

  std::vector<geometry::Point2> points_;  // closed paths repeat the first point at the end
  std::vector<double> cumulative_;        // arc length at each point
  double total_ = 0;
  double speed_ = 0;
  bool closed_ = false;
};

}  // namespace dtmr::mpc
