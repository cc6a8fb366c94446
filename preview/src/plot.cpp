#include "bvhtok/preview/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "bvhtok/preview/text.hpp"

namespace bvhtok::preview {

namespace {

constexpr Rgb kAxis{60, 60, 60}, kGrid{225, 227, 230}, kText{20, 20, 20}, kBackground{255, 255, 255};
constexpr int kScale = 2;                          // font scale: 14-pixel text
constexpr int kLeft = 70, kRight = 20, kTop = 34;  // margins around the plot area
constexpr int kBottomHistogram = 40, kBottomBars = 96;

std::string short_number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, v >= 100 ? "%.0f" : v >= 1 ? "%.1f" : "%.3f", v);
  return text;
}

void line(Image& image, int x0, int y0, int x1, int y1, Rgb c) {
  const int steps = std::max(std::abs(x1 - x0), std::abs(y1 - y0));
  for (int i = 0; i <= steps; ++i) {
    const double t = steps ? static_cast<double>(i) / steps : 0.0;
    image.set(static_cast<int>(std::lround(x0 + t * (x1 - x0))), static_cast<int>(std::lround(y0 + t * (y1 - y0))), c);
  }
}

void fill(Image& image, int x0, int y0, int x1, int y1, Rgb c) {
  for (int y = std::min(y0, y1); y < std::max(y0, y1); ++y)
    for (int x = x0; x < x1; ++x) image.set(x, y, c);
}

// The plot area's y axis from 0 to `top`, with grid lines and labels at quarters.
void draw_axes(Image& image, int x0, int y0, int x1, int y1, double top) {
  for (int q = 0; q <= 4; ++q) {
    const int y = y1 - (y1 - y0) * q / 4;
    line(image, x0, y, x1, y, q == 0 ? kAxis : kGrid);
    const std::string label = short_number(top * q / 4);
    draw_text(image, x0 - 6 - text_width(label, 1), y - 3, label, 1, kText);
  }
  line(image, x0, y0, x0, y1, kAxis);
}

void draw_legend(Image& image, int x, int y, const std::vector<PlotSeries>& series) {
  for (std::size_t s = 0; s < series.size(); ++s) {
    fill(image, x, y + 2, x + 14, y + 12, series_colour(static_cast<int>(s)));
    draw_text(image, x + 20, y, series[s].name, kScale - 1, kText);
    x += 30 + text_width(series[s].name, kScale - 1);
  }
}

void draw_histogram(Image& image, int top, int width, int height, const Chart& chart) {
  const int x0 = kLeft, x1 = width - kRight, y0 = top + kTop, y1 = top + height - kBottomHistogram;
  double peak = 1e-12;
  std::vector<std::vector<double>> fractions;
  for (const PlotSeries& s : chart.series) {
    double total = 0;
    for (double v : s.values) total += v;
    std::vector<double> f;
    for (double v : s.values) f.push_back(total > 0 ? v / total : 0.0);
    for (double v : f) peak = std::max(peak, v);
    fractions.push_back(std::move(f));
  }
  draw_axes(image, x0, y0, x1, y1, peak);
  for (int q = 0; q <= 4; ++q) {
    const std::string label = short_number(chart.x_max * q / 4);
    const int x = x0 + (x1 - x0) * q / 4;
    draw_text(image, x - text_width(label, 1) / 2, y1 + 6, label, 1, kText);
  }
  for (std::size_t s = 0; s < fractions.size(); ++s) {
    const std::vector<double>& f = fractions[s];
    const Rgb c = series_colour(static_cast<int>(s));
    int previous_y = y1;
    for (std::size_t b = 0; b < f.size(); ++b) {
      const int xa = x0 + static_cast<int>((x1 - x0) * b / f.size()), xb = x0 + static_cast<int>((x1 - x0) * (b + 1) / f.size());
      const int y = y1 - static_cast<int>(std::lround((y1 - y0) * f[b] / peak));
      line(image, xa, previous_y, xa, y, c);
      line(image, xa, y, xb, y, c);
      line(image, xa, y + 1, xb, y + 1, c);
      previous_y = y;
    }
  }
  draw_text(image, x0, top + 8, chart.title + "  (FRACTION OF SAMPLES PER BIN)", kScale - 1, kText);
}

void draw_bars(Image& image, int top, int width, int height, const Chart& chart) {
  const int x0 = kLeft, x1 = width - kRight, y0 = top + kTop, y1 = top + height - kBottomBars;
  double peak = 1e-12;
  for (const PlotSeries& s : chart.series)
    for (double v : s.values) peak = std::max(peak, std::isfinite(v) ? v : 0.0);
  draw_axes(image, x0, y0, x1, y1, peak);
  const std::size_t n = chart.categories.size(), series = std::max<std::size_t>(1, chart.series.size());
  for (std::size_t k = 0; k < n; ++k) {
    const int ga = x0 + static_cast<int>((x1 - x0) * k / n), gb = x0 + static_cast<int>((x1 - x0) * (k + 1) / n);
    const int bar = std::max(1, (gb - ga - 2) / static_cast<int>(series));
    for (std::size_t s = 0; s < chart.series.size(); ++s) {
      const double v = k < chart.series[s].values.size() && std::isfinite(chart.series[s].values[k]) ? chart.series[s].values[k] : 0.0;
      const int xa = ga + 1 + static_cast<int>(s) * bar;
      fill(image, xa, y1 - static_cast<int>(std::lround((y1 - y0) * v / peak)), xa + std::max(1, bar - 1), y1,
           series_colour(static_cast<int>(s)));
    }
    // The label, written downwards one character a line (as many as fit).
    const std::string& label = chart.categories[k];
    const int cx = (ga + gb) / 2 - 2;
    for (std::size_t i = 0; i < label.size() && i < 10; ++i)
      draw_text(image, cx, y1 + 4 + static_cast<int>(i) * 9, std::string(1, label[i]), 1, kText);
  }
  draw_text(image, x0, top + 8, chart.title, kScale - 1, kText);
}

}  // namespace

Rgb series_colour(int index) {
  static const Rgb palette[] = {{40, 100, 220}, {215, 45, 40}, {40, 160, 80}, {230, 140, 20},
                                {140, 70, 190}, {20, 170, 180}, {120, 120, 120}, {200, 80, 160}};
  return palette[static_cast<std::size_t>(index) % (sizeof palette / sizeof palette[0])];
}

Image plot_charts(const std::vector<Chart>& charts, int width, int chart_height) {
  Image image(width, std::max(1, static_cast<int>(charts.size()) * chart_height), kBackground);
  for (std::size_t i = 0; i < charts.size(); ++i) {
    const int top = static_cast<int>(i) * chart_height;
    if (charts[i].kind == Chart::Kind::Histogram) draw_histogram(image, top, width, chart_height, charts[i]);
    else draw_bars(image, top, width, chart_height, charts[i]);
    draw_legend(image, width / 2, top + 8, charts[i].series);
  }
  return image;
}

}  // namespace bvhtok::preview
