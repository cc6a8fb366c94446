// Charts as pictures (`bvhtok eval --plot`): histograms as step lines and per-category values as
// grouped bars, one colour per series, stacked vertically with titles, axis labels and a legend.
#pragma once

#include <string>
#include <vector>

#include "bvhtok/preview/image.hpp"

namespace bvhtok::preview {

/// One series of a chart: a value per histogram bin or per category.
struct PlotSeries {
  std::string name;            ///< for the legend
  std::vector<double> values;  ///< histogram: counts per bin (drawn as fractions of the series total)
};

struct Chart {
  enum class Kind { Histogram, Bars };
  Kind kind = Kind::Histogram;
  std::string title;                    ///< e.g. "JOINT SPEED (UNITS/S)"
  double x_max = 0;                     ///< histogram: the upper edge of the last bin (bins are equal, from 0)
  std::vector<std::string> categories;  ///< bars: one label per value (joint names)
  std::vector<PlotSeries> series;
};

/// The charts stacked top to bottom, each `width` x `chart_height` pixels. Series colours cycle
/// through a fixed palette (the same series index, the same colour, in every chart).
Image plot_charts(const std::vector<Chart>& charts, int width = 960, int chart_height = 280);

/// The colour of series `index` in plot_charts.
Rgb series_colour(int index);

}  // namespace bvhtok::preview
