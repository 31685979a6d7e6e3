#include "svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace mri::sim {

std::string html_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::vector<double> nice_ticks(double lo, double hi, int count) {
  std::vector<double> ticks;
  if (!(hi > lo) || count < 1) return ticks;
  const double raw = (hi - lo) / count;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  for (double t = std::ceil(lo / step) * step; t <= hi + step * 1e-9; t += step) ticks.push_back(std::abs(t) < step * 1e-9 ? 0.0 : t);
  return ticks;
}

SvgPlot::SvgPlot(std::string title, std::string x_label, std::string y_label, int width_px, int height_px)
    : title_(std::move(title)), x_label_(std::move(x_label)), y_label_(std::move(y_label)), width_(width_px), height_(height_px) {
  static int next_id = 0;
  id_ = ++next_id;  // clip paths need ids unique within the page
}

void SvgPlot::line(const std::vector<double>& x, const std::vector<double>& y, const std::string& color, const std::string& label,
                   bool dashed, double width_px) {
  series_.push_back({Series::line, x, y, color, label, dashed, width_px, 1});
}
void SvgPlot::dots(const std::vector<double>& x, const std::vector<double>& y, const std::string& color, const std::string& label,
                   double radius_px, double opacity) {
  series_.push_back({Series::dots, x, y, color, label, false, radius_px, opacity});
}
void SvgPlot::polygon(const std::vector<double>& x, const std::vector<double>& y, const std::string& fill, const std::string& label) {
  series_.push_back({Series::polygon, x, y, fill, label, false, 1, 1});
}
void SvgPlot::vertical(double x, const std::string& color, const std::string& label) {
  series_.push_back({Series::vertical, {x}, {}, color, label, true, 1.2, 1});
}
void SvgPlot::marker(double x, double y, const std::string& color, const std::string& label) {
  series_.push_back({Series::marker, {x}, {y}, color, label, false, 5, 1});
}
void SvgPlot::x_range(double lo, double hi) {
  x_fixed_ = true;
  x_lo_ = lo;
  x_hi_ = hi;
}
void SvgPlot::y_range(double lo, double hi) {
  y_fixed_ = true;
  y_lo_ = lo;
  y_hi_ = hi;
}

std::string SvgPlot::svg() const {
  const double inf = std::numeric_limits<double>::infinity();
  double xlo = inf, xhi = -inf, ylo = inf, yhi = -inf;
  for (const auto& s : series_) {
    for (double v : s.x)
      if (std::isfinite(v)) xlo = std::min(xlo, v), xhi = std::max(xhi, v);
    if (s.kind == Series::vertical) continue;
    for (double v : s.y)
      if (std::isfinite(v)) ylo = std::min(ylo, v), yhi = std::max(yhi, v);
  }
  if (x_fixed_) xlo = x_lo_, xhi = x_hi_;
  if (y_fixed_) ylo = y_lo_, yhi = y_hi_;
  if (!std::isfinite(xlo)) xlo = 0, xhi = 1;
  if (!std::isfinite(ylo)) ylo = 0, yhi = 1;
  if (xhi - xlo < 1e-9) xlo -= 0.5, xhi += 0.5;
  if (yhi - ylo < 1e-9) ylo -= 0.5, yhi += 0.5;
  if (!y_fixed_) {
    const double pad = 0.05 * (yhi - ylo);
    ylo -= pad;
    yhi += pad;
  }
  const double left = 58, right = 150, top = 28, bottom = 42;  // the legend sits on the right
  const double pw = width_ - left - right, ph = height_ - top - bottom;
  if (equal_aspect_) {  // same metres per pixel on both axes: widen the tighter range
    const double sx = (xhi - xlo) / pw, sy = (yhi - ylo) / ph;
    if (sx > sy) {
      const double c = 0.5 * (ylo + yhi), h = 0.5 * sx * ph;
      ylo = c - h, yhi = c + h;
    } else {
      const double c = 0.5 * (xlo + xhi), h = 0.5 * sy * pw;
      xlo = c - h, xhi = c + h;
    }
  }
  auto X = [&](double v) { return left + (v - xlo) / (xhi - xlo) * pw; };
  auto Y = [&](double v) { return top + (yhi - v) / (yhi - ylo) * ph; };
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(1);
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width_ << "\" height=\"" << height_ << "\" viewBox=\"0 0 " << width_ << " "
    << height_ << "\" font-family=\"sans-serif\" font-size=\"11\">\n";
  o << "<rect x=\"0\" y=\"0\" width=\"" << width_ << "\" height=\"" << height_ << "\" fill=\"white\"/>\n";
  o << "<text x=\"" << left << "\" y=\"16\" font-size=\"13\" font-weight=\"bold\">" << html_escape(title_) << "</text>\n";
  o << "<defs><clipPath id=\"c" << id_ << "\"><rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << pw << "\" height=\"" << ph
    << "\"/></clipPath></defs>\n";
  std::ostringstream tick;
  tick.precision(3);
  for (double t : nice_ticks(xlo, xhi, 8)) {
    tick.str("");
    tick << t;
    o << "<line x1=\"" << X(t) << "\" y1=\"" << top << "\" x2=\"" << X(t) << "\" y2=\"" << top + ph << "\" stroke=\"#eee\"/>";
    o << "<text x=\"" << X(t) << "\" y=\"" << top + ph + 14 << "\" text-anchor=\"middle\">" << tick.str() << "</text>\n";
  }
  for (double t : nice_ticks(ylo, yhi, 6)) {
    tick.str("");
    tick << t;
    o << "<line x1=\"" << left << "\" y1=\"" << Y(t) << "\" x2=\"" << left + pw << "\" y2=\"" << Y(t) << "\" stroke=\"#eee\"/>";
    o << "<text x=\"" << left - 4 << "\" y=\"" << Y(t) + 4 << "\" text-anchor=\"end\">" << tick.str() << "</text>\n";
  }
  o << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << pw << "\" height=\"" << ph << "\" fill=\"none\" stroke=\"#444\"/>\n";
  o << "<text x=\"" << left + pw / 2 << "\" y=\"" << height_ - 8 << "\" text-anchor=\"middle\">" << html_escape(x_label_) << "</text>\n";
  o << "<text transform=\"translate(14," << top + ph / 2 << ") rotate(-90)\" text-anchor=\"middle\">" << html_escape(y_label_) << "</text>\n";
  o << "<g clip-path=\"url(#c" << id_ << ")\">\n";
  o.precision(2);
  for (const auto& s : series_) {
    switch (s.kind) {
      case Series::polygon:
      case Series::line: {
        if (s.x.empty()) break;
        o << (s.kind == Series::polygon ? "<polygon" : "<polyline") << " points=\"";
        // Long series are thinned to about two points per pixel column.
        const std::size_t stride = std::max<std::size_t>(1, s.x.size() / static_cast<std::size_t>(2 * pw));
        for (std::size_t i = 0; i < s.x.size(); i += stride)
          if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) o << X(s.x[i]) << "," << Y(s.y[i]) << " ";
        if (s.kind == Series::polygon) o << "\" fill=\"" << s.color << "\" stroke=\"#555\" stroke-width=\"0.5\"/>\n";
        else
          o << "\" fill=\"none\" stroke=\"" << s.color << "\" stroke-width=\"" << s.size << "\"" << (s.dashed ? " stroke-dasharray=\"6,4\"" : "")
            << "/>\n";
        break;
      }
      case Series::dots:
        o << "<g fill=\"" << s.color << "\" fill-opacity=\"" << s.opacity << "\">";
        for (std::size_t i = 0; i < s.x.size(); ++i) o << "<circle cx=\"" << X(s.x[i]) << "\" cy=\"" << Y(s.y[i]) << "\" r=\"" << s.size << "\"/>";
        o << "</g>\n";
        break;
      case Series::vertical:
        o << "<line x1=\"" << X(s.x[0]) << "\" y1=\"" << top << "\" x2=\"" << X(s.x[0]) << "\" y2=\"" << top + ph << "\" stroke=\"" << s.color
          << "\" stroke-dasharray=\"5,4\" stroke-width=\"1.2\"/>\n";
        break;
      case Series::marker:
        o << "<circle cx=\"" << X(s.x[0]) << "\" cy=\"" << Y(s.y[0]) << "\" r=\"5\" fill=\"none\" stroke=\"" << s.color << "\" stroke-width=\"2\"/>\n";
        break;
    }
  }
  o << "</g>\n";
  double ly = top + 6;
  for (const auto& s : series_) {
    if (s.label.empty()) continue;
    const double lx = left + pw + 10;
    if (s.kind == Series::dots || s.kind == Series::marker || s.kind == Series::polygon)
      o << "<rect x=\"" << lx << "\" y=\"" << ly - 5 << "\" width=\"18\" height=\"8\" fill=\"" << s.color << "\" stroke=\"#555\" stroke-width=\"0.5\"/>";
    else
      o << "<line x1=\"" << lx << "\" y1=\"" << ly - 1 << "\" x2=\"" << lx + 18 << "\" y2=\"" << ly - 1 << "\" stroke=\"" << s.color
        << "\" stroke-width=\"2\"" << (s.dashed ? " stroke-dasharray=\"4,3\"" : "") << "/>";
    o << "<text x=\"" << lx + 24 << "\" y=\"" << ly + 3 << "\">" << html_escape(s.label) << "</text>\n";
    ly += 15;
  }
  o << "</svg>\n";
  return o.str();
}

}  // namespace mri::sim
