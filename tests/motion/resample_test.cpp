// Resampling by time: frame counts, exact timing, slerp, decimation.
#include <doctest/doctest.h>

#include "bvhtok/motion/resample.hpp"
#include "bvhtok/skeleton/forward_kinematics.hpp"
#include "test_support.hpp"

using namespace bvhtok;

namespace {

// One joint with ZXY rotation channels turning at a constant angular velocity about a tilted axis.
Bvh turning_joint(int frames, double fps, double degrees_per_second, const Eigen::Vector3d& axis) {
  Bvh bvh;
  Joint j;
  j.name = "spin";
  j.channels = {Channel::Xposition, Channel::Yposition, Channel::Zposition,
                Channel::Zrotation, Channel::Xrotation, Channel::Yrotation};
  bvh.skeleton.add(j);
  bvh.set_frame_time(1.0 / fps);
  bvh.frames = frames;
  Eigen::Vector3d near = Eigen::Vector3d::Zero();
  for (int f = 0; f < frames; ++f) {
    const double t = f / fps;
    const Eigen::Matrix3d r = Eigen::AngleAxisd(degrees_to_radians(degrees_per_second * t), axis.normalized()).toRotationMatrix();
    near = euler_from_matrix(r, EulerOrder::ZXY, near);
    for (double v : {3.0 * t, 100.0, -2.0 * t, radians_to_degrees(near[0]), radians_to_degrees(near[1]),
                     radians_to_degrees(near[2])})
      bvh.values.push_back(v);
  }
  return bvh;
}

Eigen::Quaterniond rotation_at(const Bvh& bvh, int frame) {
  return local_poses_from_channels(bvh).rotations[static_cast<std::size_t>(frame)];
}

}  // namespace

TEST_CASE("30 -> 20 fps: N frames give floor((N-1)*2/3)+1, even with the header's 0.0333333") {
  for (int n = 0; n <= 61; ++n) {
    const int expected = n == 0 ? 0 : (n - 1) * 2 / 3 + 1;
    CHECK(resampled_frame_count(n, 30, 20) == expected);
  }
  Bvh bvh = test::genea_skeleton();  // Frame Time: 0.0333333
  test::synthesise_smooth_motion(bvh, 18001, 30.0);
  Expected<Bvh> out = resample_to_fps(bvh, 20);
  REQUIRE(out.ok());
  CHECK(out->frames == 12001);
  CHECK(out->frame_time_text == "0.0500000");
  CHECK(resampled_frame_count(11, 20, 60) == 31);
}

TEST_CASE("a constant angular velocity stays constant after resampling, at exactly k / fps") {
  const Eigen::Vector3d axis(0.3, 1.0, -0.5);
  const Bvh bvh = turning_joint(91, 30.0, 100.0, axis);  // 3 s, 100 deg/s
  for (double fps : {20.0, 24.0, 60.0, 7.0}) {
    CAPTURE(fps);
    Expected<Bvh> out = resample_to_fps(bvh, fps);
    REQUIRE(out.ok());
    CHECK(out->frames == resampled_frame_count(91, 30, fps));
    for (int k = 0; k < out->frames; ++k) {
      const double t = k / fps;
      const Eigen::Quaterniond expected(Eigen::AngleAxisd(degrees_to_radians(100.0 * t), axis.normalized()));
      REQUIRE(rotation_at(*out, k).angularDistance(expected) < 1e-9);
      REQUIRE(out->frame(k)[0] == doctest::Approx(3.0 * t).epsilon(1e-12));  // positions linear in time
      if (k > 0) {
        const double step = rotation_at(*out, k).angularDistance(rotation_at(*out, k - 1));
        REQUIRE(step == doctest::Approx(degrees_to_radians(100.0 / fps)).epsilon(1e-9));
      }
      if (k > 0) {  // Euler angles stay continuous (no +/-180 flips)
        for (int c = 3; c < 6; ++c) REQUIRE(std::abs(out->frame(k)[c] - out->frame(k - 1)[c]) < 30.0);
      }
    }
  }
}

TEST_CASE("120 -> 20 fps on a real CMU clip: output frame k is input frame 6k") {
  Expected<Bvh> cmu = read_bvh(test::shared_file("assimp_cmu/01_01.bvh"));
  REQUIRE(cmu.ok());
  Expected<Bvh> slerped = resample_to_fps(*cmu, 20);
  Expected<Bvh> decimated = resample_to_fps(*cmu, 20, ResampleMethod::Decimate);
  REQUIRE(slerped.ok());
  REQUIRE(decimated.ok());
  CHECK(slerped->frames == 2751 / 6 + 1);
  CHECK(decimated->frames == slerped->frames);
  const WorldPoses a = forward_kinematics(*cmu);
  const WorldPoses b = forward_kinematics(*slerped);
  double worst = 0;
  for (int k = 0; k < slerped->frames; ++k)
    for (int n = 0; n < a.nodes; ++n) worst = std::max(worst, (a.positions[a.at(6 * k, n)] - b.positions[b.at(k, n)]).norm());
  CHECK(worst < 1e-9);
  // Decimation copies the values exactly.
  for (int k = 0; k < decimated->frames; ++k)
    REQUIRE(std::equal(decimated->frame(k), decimated->frame(k) + cmu->skeleton.channel_count(), cmu->frame(6 * k)));
}

TEST_CASE("resampling errors and no-ops") {
  const Bvh bvh = turning_joint(31, 30.0, 50.0, Eigen::Vector3d::UnitY());
  CHECK_FALSE(resample_to_fps(bvh, 0).ok());
  CHECK_FALSE(resample_to_fps(bvh, -5).ok());
  Expected<Bvh> bad = resample_to_fps(bvh, 20, ResampleMethod::Decimate);
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().message.find("integer ratio") != std::string::npos);
  Expected<Bvh> same = resample_to_fps(bvh, 30);
  REQUIRE(same.ok());
  CHECK(same->values == bvh.values);
  CHECK(same->frame_time_text == bvh.frame_time_text);
  Expected<Bvh> ten = resample_to_fps(bvh, 10, ResampleMethod::Decimate);
  REQUIRE(ten.ok());
  CHECK(ten->frames == 11);
}

TEST_CASE("any capture rate to any rate: 24, 25, 30, 60, 100 and 120 fps in; 20, 24, 30 and 60 out; decimation when exact") {
  const Eigen::Vector3d axis(-0.2, 1.0, 0.4);
  for (double in : {24.0, 25.0, 30.0, 60.0, 100.0, 120.0}) {
    const int frames = static_cast<int>(in * 2.5) + 1;  // 2.5 s
    const Bvh bvh = turning_joint(frames, in, 80.0, axis);
    for (double out : {20.0, 24.0, 30.0, 60.0}) {
      CAPTURE(in);
      CAPTURE(out);
      Expected<Bvh> slerped = resample_to_fps(bvh, out);
      REQUIRE(slerped.ok());
      CHECK(slerped->frames == resampled_frame_count(frames, in, out));
      CHECK(slerped->nominal_fps() == doctest::Approx(out).epsilon(1e-6));
      CHECK((slerped->frames - 1) / out == doctest::Approx(2.5).epsilon(1.0 / out));  // as long as the input, within a frame
      for (int k = 0; k < slerped->frames; ++k) {
        const Eigen::Quaterniond expected(Eigen::AngleAxisd(degrees_to_radians(80.0 * k / out), axis.normalized()));
        REQUIRE(rotation_at(*slerped, k).angularDistance(expected) < 1e-9);
      }
      const double ratio = in / out;
      Expected<Bvh> decimated = resample_to_fps(bvh, out, ResampleMethod::Decimate);
      if (std::abs(ratio - std::round(ratio)) < 1e-9 && ratio >= 1) {
        REQUIRE(decimated.ok());
        const int every = static_cast<int>(std::round(ratio));
        REQUIRE(decimated->frames == slerped->frames);
        for (int k = 0; k < decimated->frames; ++k)
          REQUIRE(std::equal(decimated->frame(k), decimated->frame(k) + 6, bvh.frame(every * k)));
      } else {
        REQUIRE_FALSE(decimated.ok());  // 25 -> 20, 24 -> 60, ...: no whole number of input frames per output frame
        CHECK(decimated.error().message.find("integer ratio") != std::string::npos);
      }
    }
  }
}
