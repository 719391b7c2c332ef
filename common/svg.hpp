#pragma once
// A small SVG canvas in world coordinates (y up) for report figures: polygons, polylines,
// markers, text, a tick-labelled frame and a legend. No dependency; the output is a plain SVG that
// browsers and report tools render.
#include <string>
#include <utility>
#include <vector>

namespace dtmr {

struct SvgStyle {
  std::string stroke = "black";
  std::string fill = "none";
  double stroke_width = 1.5;  // pixels
  double opacity = 1.0;
  std::string dash;  // e.g. "6,3"
};

class SvgCanvas {
 public:
  // World window [xmin,xmax] x [ymin,ymax] mapped onto a drawing area of `width_px` pixels,
  // keeping the aspect ratio; margins leave room for ticks, a title and the legend.
  SvgCanvas(double xmin, double xmax, double ymin, double ymax, double width_px = 900);
  // A chart: independent scales, the window fills width_px x height_px.
  SvgCanvas(double xmin, double xmax, double ymin, double ymax, double width_px, double height_px);
  // Replaces the numeric y tick labels by names at integer rows (row i at y = i).
  void RowLabels(std::vector<std::string> labels) { row_labels_ = std::move(labels); }
  // Room left of the drawing area for the y tick labels [px] (default 60).
  void LeftMargin(double px) { margin_left_ = px; }

  void Polygon(const std::vector<std::pair<double, double>>& points, const SvgStyle& style);
  void Polyline(const std::vector<std::pair<double, double>>& points, const SvgStyle& style);
  void Circle(double x, double y, double radius_world, const SvgStyle& style);
  void Marker(double x, double y, double radius_px, const SvgStyle& style);
  void Text(double x, double y, const std::string& text, double size_px = 12,
            const std::string& anchor = "middle");
  void Title(const std::string& title) { title_ = title; }
  void AxisLabels(const std::string& x_label, const std::string& y_label);
  void LegendEntry(const std::string& label, const SvgStyle& style);

  std::string ToString() const;

 private:
  double Px(double x) const;
  double Py(double y) const;

  double xmin_, xmax_, ymin_, ymax_;
  double scale_x_, scale_y_;
  std::vector<std::string> row_labels_;
  double width_, height_;
  double margin_left_ = 60, margin_right_ = 240, margin_top_ = 40, margin_bottom_ = 50;
  std::string title_, x_label_ = "x [m]", y_label_ = "y [m]";
  std::vector<std::string> body_;
  std::vector<std::pair<std::string, SvgStyle>> legend_;
};

}  // namespace dtmr
