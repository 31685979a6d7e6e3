// Small SVG line and scatter plots for the simulation report: axes with ticks, lines, dots, polygons,
// vertical markers and a legend. Ranges fit the data unless set; xy plots can keep the aspect ratio.
#pragma once

#include <string>
#include <vector>

namespace mri::sim {

class SvgPlot {
 public:
  SvgPlot(std::string title, std::string x_label, std::string y_label, int width_px = 640, int height_px = 300);

  void line(const std::vector<double>& x, const std::vector<double>& y, const std::string& color, const std::string& label,
            bool dashed = false, double width_px = 1.5);
  void dots(const std::vector<double>& x, const std::vector<double>& y, const std::string& color, const std::string& label,
            double radius_px = 1.2, double opacity = 0.6);
  void polygon(const std::vector<double>& x, const std::vector<double>& y, const std::string& fill, const std::string& label = "");
  void vertical(double x, const std::string& color, const std::string& label);  // a dashed line across the plot
  void marker(double x, double y, const std::string& color, const std::string& label);  // a ringed point
  void equal_aspect() { equal_aspect_ = true; }
  void x_range(double lo, double hi);
  void y_range(double lo, double hi);

  std::string svg() const;

 private:
  struct Series {
    enum Kind { line, dots, polygon, vertical, marker } kind;
    std::vector<double> x, y;
    std::string color, label;
    bool dashed = false;
    double size = 1.5, opacity = 1;
  };
  std::string title_, x_label_, y_label_;
  int width_, height_;
  int id_ = 0;
  bool equal_aspect_ = false;
  bool x_fixed_ = false, y_fixed_ = false;
  double x_lo_ = 0, x_hi_ = 1, y_lo_ = 0, y_hi_ = 1;
  std::vector<Series> series_;
};

// Round tick positions covering [lo, hi], about `count` of them.
std::vector<double> nice_ticks(double lo, double hi, int count);
std::string html_escape(const std::string& text);

}  // namespace mri::sim
