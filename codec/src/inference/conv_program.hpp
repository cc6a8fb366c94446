// The inference pass of the tokenizer's convolution stacks (encoder and decoder) on oneDNN, for
// tokenize and decode: activations stay in oneDNN's blocked layout (channels in zero-padded blocks
// of 16) from the first layer to the last, ReLUs and residual sums are fused into the convolutions,
// and stride-1 kernel-3 convolutions with enough frames per phase run as Winograd F(4,3)
// (winograd.hpp: half the multiply-adds). Windows run in chunks that keep a chunk's activations in
// the processor's caches. The same function as the layers up to float32 round-off (tested).
// Compiled for bfloat16, every convolution (a Winograd scheme's products included) reads its input
// rounded to bfloat16 with bfloat16 weights (oneDNN's AVX512_BF16 kernels) and sums in float32
// (a Winograd input transform writes its U in bfloat16 directly); the activations between layers,
// biases, ReLUs and residual sums stay float32.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <map>
#include <memory>
#include <vector>

namespace bvhtok::codec {

/// Whether `layer` is a torch::nn::Upsample by 2 (one scale_factor of 2, no fixed size) in mode nearest:
/// the only upsampling a ConvProgram (and the polyphase passes) take.
bool is_nearest_upsample_x2(const torch::nn::Module& layer);

/// A compiled stack of Conv1d, ReLU, Upsample(x2, nearest) and ResidualBlock layers.
class ConvProgram {
 public:
  /// Compiles `layers` for input of `input_channels` channels; nullptr when a layer is one the
  /// program does not know (another module, padding mode or stride pattern): use the layers.
  /// With `bfloat16`, the convolutions run in bfloat16 (see above; only on processors with bfloat16
  /// instructions: run() throws where oneDNN has no such kernel).
  static std::unique_ptr<ConvProgram> compile(const torch::nn::Sequential& layers, int input_channels,
                                              bool bfloat16 = false);
  ~ConvProgram();

  /// Whether `layers` (those compiled) still hold the weights the program was compiled from.
  bool current(const torch::nn::Sequential& layers) const;

  /// (N, input_channels, T) float32, any strides -> the layers' output (N, C, T'), no gradients,
  /// stored frames-major (strides T' C, 1, C: permute(0, 2, 1) of it is contiguous).
  torch::Tensor run(const torch::Tensor& x);

  /// How many convolutions run as Winograd F(4,3), and how many directly (for tests and benches).
  int winograd_convolutions() const { return convolutions_run(true); }
  int direct_convolutions() const { return convolutions_run(false); }

  /// Multiply-adds the program runs per window of `length` frames (Winograd's products, the direct
  /// convolutions' taps over padded channels): compare with the layers' nominal count.
  std::int64_t multiply_adds(std::int64_t length) const;

  /// Windows run together: as many as keep the largest activation of the chunk within kChunkBytes
  /// (so that a chunk's activations stay in the processor's caches), 8 to 256.
  std::int64_t chunk_windows(std::int64_t length) const;
  static constexpr std::int64_t kChunkBytes = std::int64_t{8} << 20;

  struct Convolution;
  struct Step;
  struct Plan;

 private:
  ConvProgram() = default;
  Plan& plan(std::int64_t windows, std::int64_t length);
  void run_steps(Plan& plan);
  int convolutions_run(bool winograd) const;  // over the plans made so far
  /// Frames of every value for input windows of `length` frames; throws when a layer gets none.
  std::vector<std::int64_t> value_lengths(std::int64_t length) const;

  std::vector<Convolution> convolutions_;
  std::vector<Step> steps_;
  bool bfloat16_ = false;
  int input_channels_ = 0;
  int output_channels_ = 0;
  int value_count_ = 1;  // value 0 is the input
  std::vector<std::int64_t> weight_versions_;
  std::map<std::pair<std::int64_t, std::int64_t>, std::unique_ptr<Plan>> plans_;  // by (windows, length)
};

}  // namespace bvhtok::codec
