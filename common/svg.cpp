#include "common/svg.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "common/throw.hpp"

namespace dtmr {
namespace {

std::string Attr(const SvgStyle& s) {
  std::ostringstream os;
  os << "stroke=\"" << s.stroke << "\" fill=\"" << s.fill << "\" stroke-width=\"" << s.stroke_width
     << "\"";
  if (s.opacity < 1.0) os << " opacity=\"" << s.opacity << "\"";
  if (!s.dash.empty()) os << " stroke-dasharray=\"" << s.dash << "\"";
  os << " stroke-linejoin=\"round\" stroke-linecap=\"round\"";
  return os.str();
}

std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

double NiceStep(double span) {
  const double raw = span / 8.0;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * p >= raw) return m * p;
  }
  return 10.0 * p;
}

}  // namespace

SvgCanvas::SvgCanvas(double xmin, double xmax, double ymin, double ymax, double width_px)
    : xmin_(xmin), xmax_(xmax), ymin_(ymin), ymax_(ymax) {
  DTMR_THROW_UNLESS(xmax > xmin && ymax > ymin, "empty SVG window [" << xmin << "," << xmax << "]x["
                                                                     << ymin << "," << ymax << "]");
  scale_x_ = scale_y_ = width_px / (xmax - xmin);
  width_ = width_px;
  height_ = scale_y_ * (ymax - ymin);
}

SvgCanvas::SvgCanvas(double xmin, double xmax, double ymin, double ymax, double width_px,
                     double height_px)
    : xmin_(xmin), xmax_(xmax), ymin_(ymin), ymax_(ymax) {
  DTMR_THROW_UNLESS(xmax > xmin && ymax > ymin && width_px > 0 && height_px > 0,
                    "empty SVG chart window");
  scale_x_ = width_px / (xmax - xmin);
  scale_y_ = height_px / (ymax - ymin);
  width_ = width_px;
  height_ = height_px;
}

double SvgCanvas::Px(double x) const {
  return margin_left_ + (x - xmin_) * scale_x_;
}
double SvgCanvas::Py(double y) const {
  return margin_top_ + (ymax_ - y) * scale_y_;
}

void SvgCanvas::Polygon(const std::vector<std::pair<double, double>>& points,
                        const SvgStyle& style) {
  std::ostringstream os;
  os << "<polygon points=\"";
  for (const auto& [x, y] : points) os << Px(x) << "," << Py(y) << " ";
  os << "\" " << Attr(style) << "/>";
  body_.push_back(os.str());
}

void SvgCanvas::Polyline(const std::vector<std::pair<double, double>>& points,
                         const SvgStyle& style) {
  if (points.empty()) return;
  std::ostringstream os;
  os << "<polyline points=\"";
  for (const auto& [x, y] : points) os << Px(x) << "," << Py(y) << " ";
  os << "\" " << Attr(style) << "/>";
  body_.push_back(os.str());
}

void SvgCanvas::Circle(double x, double y, double radius_world, const SvgStyle& style) {
  std::ostringstream os;
  os << "<circle cx=\"" << Px(x) << "\" cy=\"" << Py(y) << "\" r=\"" << radius_world * scale_x_
     << "\" " << Attr(style) << "/>";
  body_.push_back(os.str());
}

void SvgCanvas::Marker(double x, double y, double radius_px, const SvgStyle& style) {
  std::ostringstream os;
  os << "<circle cx=\"" << Px(x) << "\" cy=\"" << Py(y) << "\" r=\"" << radius_px << "\" "
     << Attr(style) << "/>";
  body_.push_back(os.str());
}

void SvgCanvas::Text(double x, double y, const std::string& text, double size_px,
                     const std::string& anchor) {
  std::ostringstream os;
  os << "<text x=\"" << Px(x) << "\" y=\"" << Py(y) << "\" font-size=\"" << size_px
     << "\" text-anchor=\"" << anchor << "\">" << Escape(text) << "</text>";
  body_.push_back(os.str());
}

void SvgCanvas::AxisLabels(const std::string& x_label, const std::string& y_label) {
  x_label_ = x_label;
  y_label_ = y_label;
}

void SvgCanvas::LegendEntry(const std::string& label, const SvgStyle& style) {
  legend_.emplace_back(label, style);
}

std::string SvgCanvas::ToString() const {
  const double total_w = margin_left_ + width_ + margin_right_;
  const double total_h = margin_top_ + height_ + margin_bottom_;
  std::ostringstream os;
  os << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << total_w << "\" height=\"" << total_h
     << "\" viewBox=\"0 0 " << total_w << " " << total_h
     << "\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n";
  os << "<rect x=\"0\" y=\"0\" width=\"" << total_w << "\" height=\"" << total_h
     << "\" fill=\"white\"/>\n";
  // Grid and ticks.
  const bool chart = scale_x_ != scale_y_;
  const double step =
      chart ? NiceStep(xmax_ - xmin_) : NiceStep(std::max(xmax_ - xmin_, ymax_ - ymin_));
  const double ystep = !row_labels_.empty() ? 1.0 : chart ? NiceStep(ymax_ - ymin_) : step;
  os << "<g stroke=\"#e4e4e4\" stroke-width=\"1\">\n";
  for (double x = std::ceil(xmin_ / step) * step; x <= xmax_ + 1e-9; x += step) {
    os << "<line x1=\"" << Px(x) << "\" y1=\"" << Py(ymin_) << "\" x2=\"" << Px(x) << "\" y2=\""
       << Py(ymax_) << "\"/>\n";
  }
  for (double y = std::ceil(ymin_ / ystep) * ystep; y <= ymax_ + 1e-9; y += ystep) {
    os << "<line x1=\"" << Px(xmin_) << "\" y1=\"" << Py(y) << "\" x2=\"" << Px(xmax_) << "\" y2=\""
       << Py(y) << "\"/>\n";
  }
  os << "</g>\n<g font-size=\"11\" fill=\"#333\">\n";
  char label[32];
  for (double x = std::ceil(xmin_ / step) * step; x <= xmax_ + 1e-9; x += step) {
    std::snprintf(label, sizeof(label), "%g", std::abs(x) < 1e-12 ? 0.0 : x);
    os << "<text x=\"" << Px(x) << "\" y=\"" << Py(ymin_) + 16 << "\" text-anchor=\"middle\">"
       << label << "</text>\n";
  }
  for (double y = std::ceil(ymin_ / ystep) * ystep; y <= ymax_ + 1e-9; y += ystep) {
    std::snprintf(label, sizeof(label), "%g", std::abs(y) < 1e-12 ? 0.0 : y);
    std::string text = label;
    if (!row_labels_.empty()) {
      const long row = std::lround(y);
      text = row >= 0 && row < static_cast<long>(row_labels_.size()) ? row_labels_[row] : "";
    }
    os << "<text x=\"" << Px(xmin_) - 6 << "\" y=\"" << Py(y) + 4 << "\" text-anchor=\"end\">"
       << Escape(text) << "</text>\n";
  }
  os << "</g>\n";
  for (const auto& element : body_) os << element << "\n";
  os << "<rect x=\"" << Px(xmin_) << "\" y=\"" << Py(ymax_) << "\" width=\"" << width_
     << "\" height=\"" << height_ << "\" fill=\"none\" stroke=\"#555\" stroke-width=\"1\"/>\n";
  os << "<text x=\"" << margin_left_ + width_ / 2 << "\" y=\"" << total_h - 12
     << "\" font-size=\"13\" text-anchor=\"middle\">" << Escape(x_label_) << "</text>\n";
  os << "<text x=\"16\" y=\"" << margin_top_ + height_ / 2 << "\" font-size=\"13\" "
     << "text-anchor=\"middle\" transform=\"rotate(-90 16 " << margin_top_ + height_ / 2 << ")\">"
     << Escape(y_label_) << "</text>\n";
  if (!title_.empty()) {
    os << "<text x=\"" << margin_left_ + width_ / 2 << "\" y=\"24\" font-size=\"16\" "
       << "text-anchor=\"middle\" font-weight=\"bold\">" << Escape(title_) << "</text>\n";
  }
  double ly = margin_top_ + 10;
  const double lx = margin_left_ + width_ + 16;
  for (const auto& [text, style] : legend_) {
    SvgStyle line_style = style;
    line_style.fill = "none";
    os << "<line x1=\"" << lx << "\" y1=\"" << ly << "\" x2=\"" << lx + 24 << "\" y2=\"" << ly
       << "\" " << Attr(line_style) << "/>\n";
    os << "<text x=\"" << lx + 30 << "\" y=\"" << ly + 4 << "\" font-size=\"12\">" << Escape(text)
       << "</text>\n";
    ly += 20;
  }
  os << "</svg>\n";
  return os.str();
}

}  // namespace dtmr
