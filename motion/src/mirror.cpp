#include "bvhtok/motion/mirror.hpp"


namespace bvhtok {
inline namespace motion {

namespace {

// The index of `node`'s k-th End Site child under `parent`, counting End Sites only.
int end_site_rank(const Skeleton& s, int node) {
  int rank = 0;
  for (int c : s.children(s.node(node).parent)) {
    if (c == node) return rank;
    rank += s.node(c).end_site ? 1 : 0;
  }
  return -1;
}

int end_site_at_rank(const Skeleton& s, int parent, int rank) {
  for (int c : s.children(parent))
    if (s.node(c).end_site && rank-- == 0) return c;
  return -1;
}

}  // namespace

Expected<std::vector<int>> mirror_partners(const Skeleton& skeleton) {
  std::vector<int> partner(static_cast<std::size_t>(skeleton.size()));
  int pairs = 0;
  for (int n = 0; n < skeleton.size(); ++n) {
    partner[static_cast<std::size_t>(n)] = n;
    const Joint& j = skeleton.node(n);
    if (j.end_site) {
      const int p = partner[static_cast<std::size_t>(j.parent)];
      const int mirrored = p == j.parent ? n : end_site_at_rank(skeleton, p, end_site_rank(skeleton, n));
      if (mirrored >= 0 && mirrored < n) {
        partner[static_cast<std::size_t>(n)] = mirrored;
        partner[static_cast<std::size_t>(mirrored)] = n;
      }
      continue;
    }
    const std::string other = left_right_partner_name(j.name);
    const int m = other.empty() ? -1 : skeleton.find(other);
    if (m >= 0 && m < n) {
      partner[static_cast<std::size_t>(n)] = m;
      partner[static_cast<std::size_t>(m)] = n;
      ++pairs;
    }
  }
  if (pairs == 0)
    return general_error("cannot mirror: no left/right joint pairs found (expected names like b_l_arm/b_r_arm "
                           "or LeftArm/RightArm)");
  return partner;
}

Expected<Bvh> mirror_left_right(const Bvh& bvh) {
  Expected<std::vector<int>> partners = mirror_partners(bvh.skeleton);
  if (!partners) return partners.error();
  const Skeleton& s = bvh.skeleton;
  Bvh out;
  out.frames = bvh.frames;
  out.frame_time = bvh.frame_time;
  out.frame_time_text = bvh.frame_time_text;
  for (int n = 0; n < s.size(); ++n) {
    Joint j = s.node(n);
    j.offset = s.node((*partners)[static_cast<std::size_t>(n)]).offset;
    j.offset.x() = -j.offset.x();
    out.skeleton.add(std::move(j));
  }
  out.values.resize(bvh.values.size());
  for (int n = 0; n < s.size(); ++n) {
    const Joint& j = s.node(n);
    const Joint& m = s.node((*partners)[static_cast<std::size_t>(n)]);
    if (j.channels.empty()) continue;
    if (m.channels.size() != j.channels.size())
      return general_error("cannot mirror: '" + j.name + "' and '" + m.name + "' have different channels");
    for (std::size_t c = 0; c < j.channels.size(); ++c) {
      // The partner's value of the same channel (its list may be in another order).
      std::size_t mc = 0;
      while (mc < m.channels.size() && m.channels[mc] != j.channels[c]) ++mc;
      if (mc == m.channels.size())
        return general_error("cannot mirror: '" + m.name + "' has no " + std::string(channel_name(j.channels[c])));
      const Channel ch = j.channels[c];
      const double sign = (ch == Channel::Xposition || ch == Channel::Yrotation || ch == Channel::Zrotation) ? -1.0 : 1.0;
      for (int f = 0; f < bvh.frames; ++f)
        out.frame(f)[j.first_channel + static_cast<int>(c)] = sign * bvh.frame(f)[m.first_channel + static_cast<int>(mc)];
    }
  }
  return out;
}

}  // namespace motion
}  // namespace bvhtok
