#include "bvhtok/interchange/scene_units.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "bvhtok/skeleton/body_part.hpp"

namespace bvhtok {
inline namespace interchange {

Eigen::Quaterniond up_rotation(UpAxis up) {
  if (up == UpAxis::Y) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(-0.5 * 3.14159265358979323846, Eigen::Vector3d::UnitX()));
}

double rest_height(const Skeleton& skeleton, UpAxis up) {
  const int axis = up == UpAxis::Y ? 1 : 2;
  std::vector<Eigen::Vector3d> world(static_cast<std::size_t>(skeleton.size()));
  double low = 0, high = 0;
  for (int n = 0; n < skeleton.size(); ++n) {
    const Joint& j = skeleton.node(n);
    world[static_cast<std::size_t>(n)] = j.parent < 0 ? j.offset : world[static_cast<std::size_t>(j.parent)] + j.offset;
    const double h = world[static_cast<std::size_t>(n)][axis];
    low = n == 0 ? h : std::min(low, h);
    high = n == 0 ? h : std::max(high, h);
  }
  return high - low;
}

SceneUnits guess_scene_units(const Skeleton& skeleton, UpAxis up) {
  constexpr double kPersonMetres = 1.7;
  struct Unit {
    double metres;
    const char* name;
  };
  const Unit units[] = {{1, "m"}, {0.01, "cm"}, {0.001, "mm"}, {0.0254, "inch"}};
  const double height = rest_height(skeleton, up);
  SceneUnits result;
  result.up = up;
  char text[160];
  if (!(height > 0) || !std::isfinite(height)) {
    result.metres_per_unit = 0.01;
    result.chosen_from = "no rest height: centimetres assumed";
    return result;
  }
  const Unit* best = &units[0];
  for (const Unit& u : units)
    if (std::abs(std::log(u.metres * height / kPersonMetres)) < std::abs(std::log(best->metres * height / kPersonMetres))) best = &u;
  const double metres = best->metres * height;
  if (metres >= 1.0 && metres <= 2.3) {
    result.metres_per_unit = best->metres;
    std::snprintf(text, sizeof text, "rest height %.4g units: %s (%.3g m)", height, best->name, metres);
  } else {
    result.metres_per_unit = kPersonMetres / height;
    std::snprintf(text, sizeof text, "rest height %.4g units fits no common unit: scaled to %.2g m tall", height, kPersonMetres);
  }
  result.chosen_from = text;
  return result;
}

double standing_lift(const Skeleton& skeleton, const WorldPoses& world) {
  const std::vector<BodyPart> parts = body_parts(skeleton);
  if (std::none_of(parts.begin(), parts.end(), is_leg) || world.positions.empty()) return 0;
  double low = world.positions[0].y(), high = low;
  for (const Eigen::Vector3d& p : world.positions) {
    low = std::min(low, p.y());
    high = std::max(high, p.y());
  }
  return 0.015 * (high - low) - low;
}

}  // namespace interchange
}  // namespace bvhtok
