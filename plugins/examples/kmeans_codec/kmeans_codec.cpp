// kmeans: an example external codec. Each window of T frames is cut into T / chunk chunks; a token
// is the index of the codebook vector nearest to the chunk's mean feature vector (k-means, trained
// by Lloyd iterations from a k-means++ start). Decoding places each token's vector at its chunk's
// centre and interpolates linearly between centres. A weak codec on purpose: it shows the whole
// interface in one page.
#include <bvhtok/plugins/registry.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <istream>
#include <limits>
#include <ostream>
#include <random>
#include <sstream>

namespace {

using bvhtok::Error;
using bvhtok::general_error;
using bvhtok::Expected;
using bvhtok::Status;
using bvhtok::Tensor;
using bvhtok::TensorView;

struct KMeansConfig {
  int codebook_size = 64;  ///< K, the number of codes
  int chunk = 4;           ///< frames per token
};

// "key: value" lines; unknown keys are errors.
Expected<KMeansConfig> parse_config(const std::string& yaml) {
  KMeansConfig config;
  std::istringstream in(yaml);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    char key[64] = {0};
    int value = 0;
    if (std::sscanf(line.c_str(), " %63[a-z_]: %d", key, &value) != 2) return bvhtok::file_error("kmeans config", "expected 'key: number', got '" + line + "'");
    if (std::string(key) == "codebook_size") config.codebook_size = value;
    else if (std::string(key) == "chunk") config.chunk = value;
    else return bvhtok::file_error("kmeans config", std::string("unknown key '") + key + "': expected codebook_size or chunk");
  }
  if (config.codebook_size < 1 || config.chunk < 1) return bvhtok::file_error("kmeans config", "codebook_size and chunk must be >= 1");
  return config;
}

class KMeansCodec : public bvhtok::Codec {
 public:
  KMeansCodec(KMeansConfig config, int frames, int features)
      : config_(config), frames_(frames), features_(features),
        codebook_(static_cast<std::size_t>(config.codebook_size) * static_cast<std::size_t>(features), 0.0f) {}

  std::string name() const override { return "kmeans"; }
  std::string config_yaml() const override {
    return "codebook_size: " + std::to_string(config_.codebook_size) + "\nchunk: " + std::to_string(config_.chunk) + "\n";
  }
  int window_frames() const override { return frames_; }
  int feature_size() const override { return features_; }
  int tokens_per_window() const override { return frames_ / config_.chunk; }
  int codebook_size() const override { return config_.codebook_size; }

  Status train(const bvhtok::CodecTrainingData& data, const bvhtok::TrainOptions& options,
               const std::function<void(const bvhtok::CodecTrainProgress&)>& progress) override {
    if (Status s = check_windows(data.train); !s) return s;
    // Each rank of a data-parallel job would hold only its shard: this codec does not synchronise, so it refuses.
    if (options.distributed.distributed())
      return general_error("kmeans trains on one process only (started as rank " + std::to_string(options.distributed.rank) +
                                 " of " + std::to_string(options.distributed.world_size) + ")");
    const std::vector<float> points = chunk_means(data.train);
    const std::size_t n = points.size() / static_cast<std::size_t>(features_);
    if (n == 0) return general_error("kmeans: no training windows");
    seed_codebook(points, n, options.seed);
    std::vector<int> assignment(n);
    for (long step = 1; step <= options.steps; ++step) {
      double error = 0;
      for (std::size_t i = 0; i < n; ++i) assignment[i] = nearest(&points[i * static_cast<std::size_t>(features_)], &error);
      const int used = update_codebook(points, assignment);
      if (progress) {
        bvhtok::CodecTrainProgress p;
        p.step = step;
        p.steps = options.steps;
        p.reconstruction = p.loss = error / static_cast<double>(n * static_cast<std::size_t>(features_));
        p.codes_used = used;
        p.perplexity = perplexity(assignment);
        progress(p);
      }
      // Between steps: the caller may want training to end now (e.g. a body-part codec whose other part failed).
      if (options.stop_check && step < options.steps)
        if (Status s = options.stop_check(); !s) return s;
    }
    return {};
  }

  Expected<Tensor> encode(const TensorView& windows) const override {
    if (Status s = check_windows(windows); !s) return s.error();
    const std::vector<float> points = chunk_means(windows);
    Tensor out = Tensor::ints({windows.shape[0], tokens_per_window()});
    double ignored = 0;
    for (std::size_t i = 0; i < out.i32.size(); ++i) out.i32[i] = nearest(&points[i * static_cast<std::size_t>(features_)], &ignored);
    return out;
  }

  Expected<Tensor> decode(const TensorView& indices) const override {
    if (indices.dtype != bvhtok::DType::Int32 || indices.shape.size() != 2 || indices.shape[1] != tokens_per_window())
      return general_error("kmeans: expected int32 (N, " + std::to_string(tokens_per_window()) + ") indices, got " + indices.describe());
    const std::int64_t windows = indices.shape[0];
    Tensor out = Tensor::floats({windows, frames_, features_});
    const int tokens = tokens_per_window();
    for (std::int64_t w = 0; w < windows; ++w)
      for (int f = 0; f < frames_; ++f) {
        // Position between chunk centres, clamped at both ends.
        const double u = std::clamp((f + 0.5) / config_.chunk - 0.5, 0.0, tokens - 1.0);
        const int a = static_cast<int>(u), b = std::min(a + 1, tokens - 1);
        const double t = u - a;
        const std::int32_t ca = indices.i32()[w * tokens + a], cb = indices.i32()[w * tokens + b];
        if (ca < 0 || cb < 0 || ca >= config_.codebook_size || cb >= config_.codebook_size)
          return general_error("kmeans: index out of range [0, " + std::to_string(config_.codebook_size) + ")");
        float* row = &out.f32[static_cast<std::size_t>((w * frames_ + f) * features_)];
        for (int p = 0; p < features_; ++p)
          row[p] = static_cast<float>((1 - t) * code(ca)[p] + t * code(cb)[p]);
      }
    return out;
  }

  Status save(std::ostream& out) const override {
    out.write(reinterpret_cast<const char*>(codebook_.data()), static_cast<std::streamsize>(codebook_.size() * sizeof(float)));
    return out ? Status{} : Status{general_error("kmeans: write failed")};
  }
  Status load(std::istream& in) override {
    in.read(reinterpret_cast<char*>(codebook_.data()), static_cast<std::streamsize>(codebook_.size() * sizeof(float)));
    return in ? Status{} : Status{general_error("kmeans: the saved codebook is truncated")};
  }

 private:
  const float* code(int k) const { return &codebook_[static_cast<std::size_t>(k) * static_cast<std::size_t>(features_)]; }

  Status check_windows(const TensorView& w) const {
    if (w.dtype != bvhtok::DType::Float32 || w.shape.size() != 3 || w.shape[1] != frames_ || w.shape[2] != features_)
      return general_error("kmeans: expected float32 (N, " + std::to_string(frames_) + ", " + std::to_string(features_) +
                                 ") windows, got " + w.describe());
    return {};
  }

  // The mean feature vector of every chunk of every window: (N * tokens, P).
  std::vector<float> chunk_means(const TensorView& w) const {
    const int tokens = tokens_per_window();
    std::vector<float> out(static_cast<std::size_t>(w.shape[0] * tokens * features_), 0.0f);
    for (std::int64_t n = 0; n < w.shape[0]; ++n)
      for (int t = 0; t < tokens; ++t)
        for (int f = t * config_.chunk; f < (t + 1) * config_.chunk; ++f)
          for (int p = 0; p < features_; ++p)
            out[static_cast<std::size_t>((n * tokens + t) * features_ + p)] +=
                w.f32()[(n * frames_ + f) * features_ + p] / static_cast<float>(config_.chunk);
    return out;
  }

  int nearest(const float* point, double* error) const {
    int best = 0;
    double best_distance = std::numeric_limits<double>::infinity();
    for (int k = 0; k < config_.codebook_size; ++k) {
      double d = 0;
      for (int p = 0; p < features_; ++p) d += std::abs(static_cast<double>(point[p]) - code(k)[p]);
      if (d < best_distance) best_distance = d, best = k;
    }
    *error += best_distance;
    return best;
  }

  // k-means++: each next code is a point drawn with probability proportional to its distance.
  void seed_codebook(const std::vector<float>& points, std::size_t n, unsigned seed) {
    std::mt19937 rng(seed);
    auto copy_point = [&](int k, std::size_t i) {
      std::copy_n(&points[i * static_cast<std::size_t>(features_)], features_, &codebook_[static_cast<std::size_t>(k) * static_cast<std::size_t>(features_)]);
    };
    copy_point(0, std::uniform_int_distribution<std::size_t>(0, n - 1)(rng));
    std::vector<double> distance(n);
    for (int k = 1; k < config_.codebook_size; ++k) {
      for (std::size_t i = 0; i < n; ++i) {
        double d = std::numeric_limits<double>::infinity();
        for (int j = 0; j < k; ++j) {
          double e = 0;
          for (int p = 0; p < features_; ++p) e += std::abs(points[i * static_cast<std::size_t>(features_) + static_cast<std::size_t>(p)] - code(j)[p]);
          d = std::min(d, e);
        }
        distance[i] = d;
      }
      copy_point(k, std::discrete_distribution<std::size_t>(distance.begin(), distance.end())(rng));
    }
  }

  // Moves each code to the mean of its points; returns how many codes have points.
  int update_codebook(const std::vector<float>& points, const std::vector<int>& assignment) {
    std::vector<double> sum(codebook_.size(), 0.0);
    std::vector<int> count(static_cast<std::size_t>(config_.codebook_size), 0);
    for (std::size_t i = 0; i < assignment.size(); ++i) {
      ++count[static_cast<std::size_t>(assignment[i])];
      for (int p = 0; p < features_; ++p)
        sum[static_cast<std::size_t>(assignment[i] * features_ + p)] += points[i * static_cast<std::size_t>(features_) + static_cast<std::size_t>(p)];
    }
    int used = 0;
    for (int k = 0; k < config_.codebook_size; ++k) {
      if (count[static_cast<std::size_t>(k)] == 0) continue;  // an empty code keeps its place
      ++used;
      for (int p = 0; p < features_; ++p)
        codebook_[static_cast<std::size_t>(k * features_ + p)] = static_cast<float>(sum[static_cast<std::size_t>(k * features_ + p)] / count[static_cast<std::size_t>(k)]);
    }
    return used;
  }

  double perplexity(const std::vector<int>& assignment) const {
    std::vector<double> p(static_cast<std::size_t>(config_.codebook_size), 0.0);
    for (int a : assignment) p[static_cast<std::size_t>(a)] += 1.0 / static_cast<double>(assignment.size());
    double entropy = 0;
    for (double q : p)
      if (q > 0) entropy -= q * std::log(q);
    return std::exp(entropy);
  }

  KMeansConfig config_;
  int frames_, features_;
  std::vector<float> codebook_;
};

// The factory: windows of shape.window_frames x shape.feature_size (shape.joints names the joints, unused here).
Expected<std::unique_ptr<bvhtok::Codec>> create(const std::string& yaml, const bvhtok::CodecShape& shape) {
  const int frames = shape.window_frames, features = shape.feature_size;
  Expected<KMeansConfig> config = parse_config(yaml);
  if (!config) return config.error();
  if (frames % config->chunk != 0)
    return general_error("kmeans: window of " + std::to_string(frames) + " frames is not a multiple of chunk " + std::to_string(config->chunk));
  return std::unique_ptr<bvhtok::Codec>(new KMeansCodec(*config, frames, features));
}

}  // namespace

BVHTOK_PLUGIN(registrar) {
  registrar->add_codec({"kmeans", "example plugin: k-means of chunk means (T/chunk tokens per window)", &create, ""});
}
