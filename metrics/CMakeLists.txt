# bvhtok::metrics: objective gesture metrics over forward-kinematics joint positions (jerk,
# acceleration, speed histograms and Hellinger distances, seam jerk ratio, beat alignment with
# speech onsets, diversity, the Frechet distance of FGD features). Depends on bvhtok::skeleton, bvhtok::motion and bvhtok::audio only.
# The onset detector uses its own radix-2 FFT (no FFT library). Definitions: data-spec/metrics.md.
bvhtok_module(metrics
  src/metrics.cpp
  src/beats.cpp
  src/frechet.cpp
)
target_link_libraries(bvhtok_metrics PUBLIC bvhtok::motion bvhtok::audio bvhtok::skeleton)
